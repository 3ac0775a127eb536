// The page's calendar layout (web/calendar.js), in node: which rows a
// person sees, where each bar begins and ends on the span, and why a
// session's bar ends where it does.
//
//   TZ=UTC node --test calendar_test.mjs
import assert from 'node:assert/strict';
import {test} from 'node:test';

import {dueText, layoutCalendar} from '../../web/calendar.js';

const now = Date.parse('2027-01-15T09:00:00Z');
const hour = 3_600_000;
const iso = (ms) => new Date(ms).toISOString();
// The span is [now - span/20, now + span): an hour ahead starts 3 minutes back.
const spanMs = hour;
const at = (ms) => (ms - (now - spanMs / 20)) / (spanMs * 1.05);

// As GET /v1/nodes answers: another application's session shows as busy
// with no holder.
const nodes = [
    {name: 'a', state: 'alive', pipes: [{index: 0, state: 'busy', holder: 's1'}]},
    {name: 'b', state: 'alive', pipes: [{index: 0, state: 'busy'}]},
    {name: 'c', state: 'lost', pipes: [{index: 0, state: 'free'}]},
];

test('a row per alive pipe; a session ends at its until, a busy pipe at the span', () => {
    const layout = layoutCalendar({
        nodes, sessions: [{id: 's1', until: iso(now + hour / 2)}], now, spanMs,
    });
    assert.deepEqual(layout.rows.map((r) => r.label), ['a/0', 'b/0']);
    const [session] = layout.rows[0].bars;
    assert.equal(session.kind, 'session');
    assert.equal(session.label, 's1 until 09:30');
    assert.match(session.title, /its pipes go to a reservation at 09:30/);
    assert.ok(Math.abs(session.start - at(now)) < 1e-12);
    assert.ok(Math.abs(session.end - at(now + hour / 2)) < 1e-12);
    assert.equal(layout.rows[1].bars[0].kind, 'busy');
    assert.equal(layout.rows[1].bars[0].end, 1);
    assert.ok(Math.abs(layout.now - 1 / 21) < 1e-12, 'now is a twentieth of the span in');
});

test('a named reservation lies on its pipes, a count on a row of its own, clipped', () => {
    const layout = layoutCalendar({
        nodes, now, spanMs,
        reservations: [
            {id: 'r1', pipe_ids: ['a/0', 'z/3'], start: iso(now + hour / 2),
             end: iso(now + 2 * hour), lend: 'LEND_UNTIL_NEEDED', guaranteed: false,
             shortfall: 'pipe z/3 is on no alive node'},
            {id: 'r2', pipes: 2, start: iso(now + hour / 4), end: iso(now + hour / 2)},
            {id: 'r3', pipes: 1, start: iso(now + 3 * hour), end: iso(now + 4 * hour)},
        ],
    });
    const labels = layout.rows.map((r) => r.label);
    assert.deepEqual(labels, ['a/0', 'b/0', 'z/3 (not alive)', 'r2: any 2 pipe(s)',
                              'r3: any 1 pipe(s)']);
    const r1 = layout.rows[0].bars.find((b) => b.kind === 'reservation');
    assert.equal(r1.kind, 'reservation');
    assert.ok(Math.abs(r1.start - at(now + hour / 2)) < 1e-12);
    assert.equal(r1.end, 1, 'past the span: clipped to its end');
    assert.match(r1.title, /lends idle pipes until needed; not guaranteed: pipe z\/3/);
    assert.equal(layout.rows[4].bars.length, 0, 'after the span: not drawn');
});

test('the reservation being made is drawn where it would go', () => {
    const draft = {pipes: 1, start: iso(now), end: iso(now + hour / 4)};
    const layout = layoutCalendar({nodes, now, spanMs, draft});
    const row = layout.rows.at(-1);
    assert.equal(row.label, 'new: any 1 pipe(s)');
    assert.equal(row.bars[0].kind, 'draft');
    const named = layoutCalendar({nodes, now, spanMs, draft: {...draft, pipe_ids: ['b/0']}});
    assert.deepEqual(named.rows[1].bars.map((b) => b.kind), ['busy', 'draft']);
});

test('ticks fall on whole steps inside the span', () => {
    const layout = layoutCalendar({now, spanMs});
    assert.deepEqual(layout.ticks.map((t) => t.label),
                     ['09:00', '09:10', '09:20', '09:30', '09:40', '09:50']);
    for (const t of layout.ticks) assert.ok(t.at >= 0 && t.at < 1);
});

test('a session says when its pipes are due, warned once the server warned', () => {
    const until = iso(now + 20_000);
    assert.deepEqual(dueText({until}),
                     {text: 'handed over to a reservation at 09:00', warning: false});
    const warned = {until, events: [{kind: 'SESSION_EVENT_KIND_HANDOVER_DUE', time: iso(now)}]};
    assert.deepEqual(dueText(warned),
                     {text: '⚠ handed over to a reservation at 09:00', warning: true});
    assert.equal(dueText({borrowed_from: 'r2'}).text, 'on idle pipes of reservation r2');
    assert.equal(dueText({}).text, '');
});
