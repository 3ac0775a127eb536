// The calendar: per pipe, a timeline of the sessions on it (ending at their
// `until` where a reservation will take the pipe) and the reservations that
// name it; a row per reservation of a count of pipes; a line at now; and the
// reservation being made, drawn where it would go before it is asked for.
// layoutCalendar is pure (tested in node); renderCalendar puts its rows in
// the page.

const minuteMs = 60_000;

const time = (text) => (text ? Date.parse(text) : NaN);

function clock(ms) {
    const d = new Date(ms);
    const two = (n) => String(n).padStart(2, '0');
    return `${two(d.getHours())}:${two(d.getMinutes())}`;
}

// What a session's pipes are due for, shown under its state: a
// reservation's start (its `until`), marked once the server's hand-over
// warning came (the HANDOVER_DUE event); or the reservation whose idle
// pipes it borrows.
export function dueText(session) {
    if (session.until) {
        const until = time(session.until);
        const warned = (session.events ?? []).some(
            (e) => e.kind === 'SESSION_EVENT_KIND_HANDOVER_DUE' && time(e.time) <= until);
        return {text: `${warned ? '⚠ ' : ''}handed over to a reservation at ${clock(until)}`,
                warning: warned};
    }
    if (session.borrowed_from) {
        return {text: `on idle pipes of reservation ${session.borrowed_from}`, warning: false};
    }
    return {text: '', warning: false};
}

// Tick spacing: the first of these that gives at most eight ticks.
const tickSteps = [5, 10, 15, 30, 60, 120, 180, 360].map((m) => m * minuteMs);

// Rows of bars, each bar's `start` and `end` fractions of the span
// [from, to), clipped to it; bars wholly outside it are left out.
export function layoutCalendar({nodes = [], reservations = [], sessions = [], draft = null, now,
                                spanMs}) {
    const from = now - spanMs / 20;
    const to = now + spanMs;
    const at = (ms) => (Math.min(Math.max(ms, from), to) - from) / (to - from);
    const bar = (kind, label, start, end, title) =>
        end <= from || start >= to ? null
                                   : {kind, label, title, start: at(start), end: at(end)};
    const byId = new Map(sessions.map((s) => [s.id, s]));
    const rows = [];
    const pipeRows = new Map();
    for (const node of nodes) {
        if (node.state !== 'alive') continue;
        for (const pipe of node.pipes ?? []) {
            const name = `${node.name}/${pipe.index ?? 0}`;
            const row = {label: name, bars: []};
            const session = pipe.holder ? byId.get(pipe.holder) : undefined;
            if (session) {
                const until = time(session.until);
                const end = Number.isNaN(until) ? to : until;
                const why = !Number.isNaN(until)
                    ? `its pipes go to a reservation at ${clock(until)}`
                    : session.borrowed_from
                        ? `on idle pipes that reservation ${session.borrowed_from} lends`
                        : 'no reservation needs its pipes';
                const label = session.id + (Number.isNaN(until) ? '' : ` until ${clock(until)}`) +
                              (session.borrowed_from ? ` (borrowed from ${session.borrowed_from})`
                                                     : '');
                row.bars.push(bar('session', label, now, end, `${session.id}: ${why}`));
            } else if (pipe.state === 'busy') {
                row.bars.push(bar('busy', 'busy', now, to, "another application's session"));
            }
            pipeRows.set(name, row);
            rows.push(row);
        }
    }
    const place = (kind, what, label, title) => {
        const start = time(what.start);
        const end = time(what.end);
        if (Number.isNaN(start) || Number.isNaN(end)) return;
        if ((what.pipe_ids ?? []).length > 0) {
            for (const name of what.pipe_ids) {
                let row = pipeRows.get(name);
                if (!row) {
                    // A pipe no alive node has: shown, so that its lack is seen.
                    row = {label: `${name} (not alive)`, bars: []};
                    pipeRows.set(name, row);
                    rows.push(row);
                }
                row.bars.push(bar(kind, label, start, end, title));
            }
        } else {
            rows.push({label: `${label}: any ${what.pipes} pipe(s)`,
                       bars: [bar(kind, label, start, end, title)]});
        }
    };
    for (const r of reservations) {
        const lend = r.lend && r.lend !== 'LEND_NONE'
            ? `, lends idle pipes ${r.lend === 'LEND_UNTIL_NEEDED' ? 'until needed' : 'never mind'}`
            : '';
        const doubt = r.guaranteed === false ? `; not guaranteed: ${r.shortfall}` : '';
        place('reservation', r, r.id,
              `reservation ${r.id} ${clock(time(r.start))}–${clock(time(r.end))}${lend}${doubt}`);
    }
    if (draft) place('draft', draft, 'new', 'the reservation being made');
    for (const row of rows) row.bars = row.bars.filter(Boolean);

    const step = tickSteps.find((s) => spanMs / s <= 8) ?? tickSteps[tickSteps.length - 1];
    const ticks = [];
    for (let t = Math.ceil(from / step) * step; t < to; t += step) {
        ticks.push({at: at(t), label: clock(t)});
    }
    return {from, to, now: at(now), rows, ticks};
}

// Replaces `container`'s rows with the layout's.
export function renderCalendar(container, layout) {
    const percent = (f) => `${(100 * f).toFixed(3)}%`;
    const rows = layout.rows.map((row) => {
        const line = document.createElement('div');
        line.className = 'calendar-row';
        const label = document.createElement('span');
        label.className = 'calendar-label';
        label.textContent = row.label;
        const track = document.createElement('div');
        track.className = 'calendar-track';
        for (const b of row.bars) {
            const el = document.createElement('span');
            el.className = `calendar-bar ${b.kind}`;
            el.style.left = percent(b.start);
            el.style.width = percent(Math.max(b.end - b.start, 0.002));
            el.textContent = b.label;
            el.title = b.title;
            track.append(el);
        }
        const now = document.createElement('span');
        now.className = 'calendar-now';
        now.style.left = percent(layout.now);
        track.append(now);
        line.append(label, track);
        return line;
    });
    const axis = document.createElement('div');
    axis.className = 'calendar-row calendar-axis';
    const spacer = document.createElement('span');
    spacer.className = 'calendar-label';
    const ticks = document.createElement('div');
    ticks.className = 'calendar-track';
    for (const tick of layout.ticks) {
        const el = document.createElement('span');
        el.className = 'calendar-tick';
        el.style.left = percent(tick.at);
        el.textContent = tick.label;
        ticks.append(el);
    }
    axis.append(spacer, ticks);
    container.replaceChildren(...rows, axis);
}
