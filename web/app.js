// The page: a key, its sessions, a form to start one, and the live view of
// one session with its channels' statistics.
import {Api} from './api.js';
import {CameraLink} from './camera.js';
import {dueText, layoutCalendar, renderCalendar} from './calendar.js';
import {attachControls} from './controls.js';
import {channelColor, channelOrder, drawOverlay, sharesShown} from './overlay.js';
import {drawPlot} from './plot.js';
import {openStream} from './stream.js';

const keyStorage = 'tessera.apiKey';
// How often the page asks for the session list and, while a session is in
// view, its statistics: often enough to follow, rarely enough to cost the
// server nothing it notices.
const sessionsEveryMs = 2000;
const statsEveryMs = 1000;
// The frame rate shown counts the frames of the last two seconds.
const fpsWindowMs = 2000;

const $ = (id) => document.getElementById(id);

let api = null;
let sessionsTimer = null;
let view = null;

function showError(error) {
    $('error-text').textContent = error.message ?? String(error);
    $('error').hidden = false;
}

function clearError() {
    $('error').hidden = true;
    $('error-text').textContent = '';
}

const milliseconds = (seconds) =>
    seconds === undefined || seconds === null ? '–' : (seconds * 1000).toFixed(2);

function cell(row, text, className) {
    const td = row.insertCell();
    td.textContent = text;
    if (className) td.className = className;
    return td;
}

function button(label, onClick) {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = label;
    b.addEventListener('click', onClick);
    return b;
}

// ---- sessions -------------------------------------------------------------

const clockTime = (text) => new Date(text).toLocaleTimeString();

// Rows are kept and updated in place, so that a button under the pointer
// stays the same element from one refresh to the next.
function renderSessions(sessions) {
    const body = $('sessions').tBodies[0];
    const old = new Map([...body.rows].map((row) => [row.dataset.id, row]));
    for (const s of sessions) {
        let row = old.get(s.id);
        old.delete(s.id);
        if (!row) {
            row = document.createElement('tr');
            row.dataset.id = s.id;
            for (const className of ['', '', '', 'number', 'number', '']) {
                row.insertCell().className = className;
            }
        }
        row.className = view && view.id === s.id ? 'selected' : '';
        const cells = row.cells;
        cells[0].textContent = s.id;
        cells[1].textContent = s.config;
        cells[2].textContent = s.state + (s.error ? `: ${s.error}` : '');
        // Under its state, what its pipes are due for.
        const pipes = dueText(s);
        if (pipes.text) {
            const due = document.createElement('div');
            due.className = pipes.warning ? 'due warning' : 'due';
            due.textContent = pipes.text;
            cells[2].append(due);
        }
        cells[3].textContent = s.frames_done;
        cells[4].textContent = (s.frames_per_second ?? 0).toFixed(1);
        const live = s.state !== 'closed' && s.state !== 'failed';
        if (row.dataset.live !== String(live)) {
            row.dataset.live = String(live);
            cells[5].replaceChildren(...(live ? [button('View', () => openView(s.id)),
                                                 button('Delete', () => deleteSession(s.id))]
                                              : []));
        }
        body.append(row);
    }
    for (const row of old.values()) row.remove();
    $('no-sessions').hidden = sessions.length > 0;
}

async function refreshSessions() {
    if (!api) return;
    try {
        const [answer, nodes, reservations] =
            await Promise.all([api.sessions(), api.nodes(), api.reservations()]);
        calendar.sessions = answer.sessions ?? [];
        calendar.nodes = nodes.nodes ?? [];
        calendar.reservations = reservations.reservations ?? [];
        renderSessions(calendar.sessions);
        renderReservations(calendar.reservations);
        drawCalendar();
    } catch (e) {
        showError(e);
    }
}

// ---- the calendar and reservations ----------------------------------------

// What the last refresh brought; the draft redraws from it between refreshes.
const calendar = {sessions: [], nodes: [], reservations: []};

// A datetime-local input's value, local time, to RFC 3339; null when empty.
function inputTime(input) {
    return input.value ? new Date(input.value).toISOString() : null;
}

function localInput(ms) {
    const d = new Date(ms - new Date(ms).getTimezoneOffset() * 60_000);
    return d.toISOString().slice(0, 16);
}

// The reservation the form describes, as the API takes it; null while the
// form does not describe one.
function reservationRequest() {
    const start = inputTime($('reserve-start'));
    const end = inputTime($('reserve-end'));
    if (!start || !end) return null;
    const ids = $('reserve-pipe-ids').value.split(',').map((p) => p.trim()).filter(Boolean);
    const request = {start, end, lend: $('reserve-lend').value};
    if (ids.length) request.pipe_ids = ids;
    else request.pipes = Number($('reserve-pipes').value);
    return request;
}

function drawCalendar() {
    const layout = layoutCalendar({...calendar, draft: reservationRequest(), now: Date.now(),
                                   spanMs: Number($('calendar-span').value)});
    renderCalendar($('calendar'), layout);
}

const lendText = {LEND_UNTIL_NEEDED: 'until needed', LEND_NEVER_MIND: 'for the window'};

function renderReservations(reservations) {
    const body = $('reservations').tBodies[0];
    body.replaceChildren(...reservations.map((r) => {
        const row = document.createElement('tr');
        cell(row, r.id);
        cell(row, (r.pipe_ids ?? []).length ? r.pipe_ids.join(', ') : String(r.pipes));
        cell(row, new Date(r.start).toLocaleString());
        cell(row, new Date(r.end).toLocaleString());
        cell(row, r.state + (r.displaces ? `, displaces ${r.displaces}` : '') +
                  (r.lent ? `, lent to ${r.lent}` : ''));
        cell(row, lendText[r.lend] ?? 'no');
        cell(row, r.guaranteed ? 'yes' : `no: ${r.shortfall}`, r.guaranteed ? '' : 'warning');
        row.insertCell().append(button('Delete', () => deleteReservation(r.id)));
        return row;
    }));
}

async function reserve(event) {
    event.preventDefault();
    const request = reservationRequest();
    if (!request) return;
    $('reserve').disabled = true;
    try {
        await api.createReservation(request);
        clearError();
        await refreshSessions();
    } catch (e) {
        showError(e);
    } finally {
        $('reserve').disabled = false;
    }
}

async function deleteReservation(id) {
    try {
        await api.deleteReservation(id);
        clearError();
    } catch (e) {
        showError(e);
    }
    refreshSessions();
}

async function deleteSession(id) {
    try {
        await api.deleteSession(id);
        if (view && view.id === id) closeView();
        clearError();
    } catch (e) {
        showError(e);
    }
    refreshSessions();
}

function fillSelect(select, names, preferred) {
    select.replaceChildren(...names.map((n) => new Option(n, n)));
    if (names.includes(preferred)) select.value = preferred;
}

async function loadSamples() {
    try {
        const samples = await api.samples();
        fillSelect($('config'), samples.configs ?? [], '2D-2');
        fillSelect($('scene'), samples.scenes ?? [], 'sphere');
    } catch (e) {
        showError(e);
    }
}

async function startSession(event) {
    event.preventDefault();
    const request = {
        config: $('config').value,
        scene: $('scene').value,
        width: Number($('width').value),
        height: Number($('height').value),
        continuous: $('continuous').checked,
    };
    if ($('interactive').value === 'reduced') {
        request.interactive = {resolution_scale: 0.5, lod: 0.1, sample_distance_scale: 2};
    }
    $('start').disabled = true;
    try {
        const session = await api.createSession(request);
        clearError();
        await refreshSessions();
        openView(session.id);
    } catch (e) {
        showError(e);
    } finally {
        $('start').disabled = false;
    }
}

// ---- the live view --------------------------------------------------------

function drawFrame(frame) {
    const canvas = $('frame');
    // A still (and a pulled frame) has the destination's size; interactive
    // frames come smaller (halved by the stream, drawn at a lower
    // resolution) and are drawn scaled to it.
    if ((frame.still && !frame.interactive) || !view.sized) {
        if (canvas.width !== frame.bitmap.width || canvas.height !== frame.bitmap.height) {
            canvas.width = frame.bitmap.width;
            canvas.height = frame.bitmap.height;
            $('overlay').width = canvas.width;
            $('overlay').height = canvas.height;
            drawShares();
        }
        view.sized = true;
    }
    canvas.getContext('2d').drawImage(frame.bitmap, 0, 0, canvas.width, canvas.height);
    frame.bitmap.close();
    $('frame-number').textContent = String(frame.frame);
    $('quality').textContent = frame.interactive ? 'moving' : 'still';
    view.shown.push(performance.now());
    showRate();
}

// Frames shown over the last seconds; the statistics timer calls it too, so
// that the rate falls to nothing when frames stop.
function showRate() {
    const now = performance.now();
    while (view.shown.length && view.shown[0] < now - fpsWindowMs) view.shown.shift();
    $('fps').textContent = (view.shown.length / (fpsWindowMs / 1000)).toFixed(1);
}

function drawShares() {
    const overlay = $('overlay');
    if (!view || overlay.hidden) return;
    const frames = view.stats?.frames ?? [];
    const last = frames[frames.length - 1];
    const shares = sharesShown(last?.shares ?? []);
    drawOverlay(overlay.getContext('2d'), shares, channelOrder(shares));
}

function shareText(shares, destinationArea) {
    return shares.map((s) => {
        const r = s.range ?? {};
        if ((r.start ?? 0) !== 0 || (r.end ?? 1) !== 1) {
            return `[${(r.start ?? 0).toFixed(3)} ${(r.end ?? 1).toFixed(3)}]`;
        }
        const v = s.viewport ?? {};
        return `${((100 * (v.w ?? 0) * (v.h ?? 0)) / destinationArea).toFixed(1)} %`;
    }).join(', ');
}

// Transfer: encoding the output frames, waiting for the input frames and
// decoding them (a render client's, so only in the busiest row); none when
// the frame moved no pixels between channels.
function transferTime(stages) {
    const parts = ['compress', 'wait', 'decompress'].filter((k) => k in stages);
    return parts.length ? parts.reduce((sum, k) => sum + stages[k], 0) : undefined;
}

function renderChannelStats(frame) {
    const body = $('channel-stats').tBodies[0];
    body.replaceChildren();
    if (!frame) return;
    const shares = sharesShown(frame.shares ?? []);
    const channels = [...new Set([...channelOrder(frame.shares ?? []),
                                  ...Object.keys(frame.channel_draw ?? {})])].sort();
    const canvas = $('frame');
    const area = canvas.width * canvas.height || 1;
    for (const channel of channels) {
        const row = body.insertRow();
        const name = cell(row, channel);
        const swatch = document.createElement('span');
        swatch.className = 'swatch';
        swatch.style.background = channelColor(channelOrder(shares).indexOf(channel));
        name.prepend(swatch);
        cell(row, shareText(shares.filter((s) => s.channel === channel), area));
        const own = frame.channels?.[channel]?.stages ?? {};
        cell(row, milliseconds(own.draw), 'number');
        cell(row, milliseconds(own.readback), 'number');
        cell(row, milliseconds(transferTime(own)), 'number');
        cell(row, milliseconds(own.assemble), 'number');
    }
    const stages = frame.stages ?? {};
    $('stats-frame').textContent =
        `frame ${frame.frame}: ${milliseconds(frame.seconds)} ms, ${frame.bytes ?? 0} bytes sent`;
    const row = body.insertRow();
    row.className = 'total';
    cell(row, 'busiest');
    cell(row, '');
    cell(row, milliseconds(stages.draw), 'number');
    cell(row, milliseconds(stages.readback), 'number');
    cell(row, milliseconds(transferTime(stages)), 'number');
    cell(row, milliseconds(stages.assemble), 'number');
}

async function refreshStats() {
    const current = view;
    if (!current) return;
    showRate();
    try {
        const stats = await api.stats(current.id);
        if (view !== current) return;
        current.stats = stats;
        const frames = stats.frames ?? [];
        $('session-fps').textContent = (stats.frames_per_second ?? 0).toFixed(1);
        renderChannelStats(frames[frames.length - 1]);
        drawPlot($('plot'), frames);
        drawShares();
    } catch (e) {
        if (view === current) showError(e);
    }
}

// The interactive frames stay the server's (JPEG 60 at half size); the
// still, once the camera rests, is the user's choice.
function stillQuality() {
    return {still: $('still').value};
}

function openView(id) {
    closeView();
    $('view').hidden = false;
    $('view-id').textContent = id;
    $('frame-number').textContent = '–';
    $('fps').textContent = '–';
    $('session-fps').textContent = '–';
    $('quality').textContent = '–';
    const current = {id, shown: [], stats: null, sized: false};
    view = current;
    current.stream = openStream(api, id, {
        onFrame: (frame) => {
            if (view === current) drawFrame(frame);
            else frame.bitmap.close();
        },
        onError: (e) => {
            if (view === current) showError(e);
        },
        onTransport: (name) => {
            if (view === current) $('transport').textContent = name;
        },
        quality: stillQuality(),
    });
    current.camera = new CameraLink(api, id, current.stream, (e) => {
        if (view === current) showError(e);
    });
    current.detach = attachControls($('frame'), {
        orbit: (azimuth, elevation) => current.camera.orbit(azimuth, elevation),
        pan: (dx, dy, height) => current.camera.move(dx, dy, height),
        zoom: (factor) => current.camera.zoom(factor),
    });
    current.statsTimer = setInterval(refreshStats, statsEveryMs);
    refreshStats();
    for (const row of $('sessions').tBodies[0].rows) {
        row.className = row.dataset.id === id ? 'selected' : '';
    }
}

function closeView() {
    if (!view) return;
    clearInterval(view.statsTimer);
    view.detach();
    view.stream.close();
    view = null;
    $('view').hidden = true;
    for (const row of $('sessions').tBodies[0].rows) row.className = '';
}

// ---- the key --------------------------------------------------------------

function useKey(key) {
    closeView();
    clearInterval(sessionsTimer);
    sessionsTimer = null;
    api = key ? new Api(key) : null;
    $('sessions').tBodies[0].replaceChildren();
    $('reservations').tBodies[0].replaceChildren();
    Object.assign(calendar, {sessions: [], nodes: [], reservations: []});
    drawCalendar();
    if (!api) return;
    clearError();
    loadSamples();
    refreshSessions();
    sessionsTimer = setInterval(refreshSessions, sessionsEveryMs);
}

function start() {
    $('key-form').addEventListener('submit', (event) => {
        event.preventDefault();
        const key = $('key').value.trim();
        localStorage.setItem(keyStorage, key);
        useKey(key);
    });
    $('forget-key').addEventListener('click', () => {
        localStorage.removeItem(keyStorage);
        $('key').value = '';
        useKey(null);
    });
    $('error-dismiss').addEventListener('click', clearError);
    $('start-form').addEventListener('submit', startSession);
    $('reserve-form').addEventListener('submit', reserve);
    for (const id of ['reserve-pipes', 'reserve-pipe-ids', 'reserve-start', 'reserve-end',
                      'calendar-span']) {
        $(id).addEventListener('input', drawCalendar);
    }
    // A reservation of the next hour, from the next whole minute, to begin with.
    const minute = Math.ceil(Date.now() / 60_000) * 60_000;
    $('reserve-start').value = localInput(minute);
    $('reserve-end').value = localInput(minute + 3_600_000);
    $('close-view').addEventListener('click', closeView);
    $('overlay-toggle').addEventListener('change', (event) => {
        $('overlay').hidden = !event.target.checked;
        drawShares();
    });
    $('still').addEventListener('change', () => {
        // Pulled frames have no quality to ask for: only the WebSocket does.
        if (view) view.stream.send({quality: stillQuality()});
    });
    // A link may carry a key and a session to open (`#key=K&session=ID`, as
    // the demo prints): the fragment never reaches a server, and it is
    // taken off the address bar at once so the key is not left in sight.
    const link = new URLSearchParams(location.hash.slice(1));
    if (link.has('key')) {
        localStorage.setItem(keyStorage, link.get('key'));
        history.replaceState(null, '', location.pathname + location.search);
    }
    const stored = localStorage.getItem(keyStorage);
    if (stored) {
        $('key').value = stored;
        useKey(stored);
        if (link.has('session')) openView(link.get('session'));
    }
}

start();
