// The web page in headless Chromium against a real tessera-server with
// synthetic local workers: a key entered, a session started, a frame on the
// canvas, an orbit that changes it, the tile overlay drawn. Screenshots go
// to --out. Every process it starts is stopped at the end, also on failure.
//
//   node page_test.mjs --bin BUILD/bin --source SOURCE_DIR --out BUILD/browser
//
// With --backend egl --scene dragon it renders with VTK instead, as for the
// README's screenshot (docs/page.png is its overlay.png).
import {mkdirSync, rmSync} from 'node:fs';
import path from 'node:path';
import {parseArgs} from 'node:util';

import {call, canvasPixels, changedFraction, check, log, runTest, startServer, stopGroup,
        waitFor} from './harness.mjs';

const {values: args} = parseArgs({
    options: {
        bin: {type: 'string'},
        source: {type: 'string'},
        out: {type: 'string'},
        chromium: {type: 'string', default: '/usr/bin/chromium'},
        config: {type: 'string', default: '2D-2'},
        scene: {type: 'string', default: 'sphere'},
        backend: {type: 'string', default: 'synthetic'},
    },
});
for (const name of ['bin', 'source', 'out']) {
    if (!args[name]) {
        console.error(`page_test: --${name} missing; usage: node page_test.mjs --bin DIR ` +
                      '--source DIR --out DIR');
        process.exit(2);
    }
}

let chromium;
try {
    ({chromium} = await import('playwright-core'));
} catch (e) {
    console.error('page_test: cannot load playwright-core (' + e.message + '); run ' +
                  'deploy/install-deps.sh, which runs npm ci --prefix tests/browser');
    process.exit(1);
}

// The whole test stays well inside ctest's 150 s; each wait below is
// shorter still and names what it waited for.
const totalMs = 110_000;
const startMs = 40_000;
const frameMs = 20_000;
const adminToken = 'browser-test-admin-token';

const started = [];  // child processes, stopped in `stop`
let browser = null;
let page = null;  // kept for a screenshot of a failure

async function stop() {
    if (browser) {
        await browser.close().catch((e) => log('closing the browser:', e.message));
        browser = null;
    }
    for (const child of started.splice(0)) await stopGroup(child);
}

const frameNumber = async (page) => Number(await page.textContent('#frame-number'));

async function run() {
    const base = await startServer({...args, adminToken, startMs, started});
    log('server at', base);
    // Sessions need the workers' pipes: wait until both agents joined.
    await waitFor('two nodes with pipes', startMs, async () => {
        const answer = await call(base, adminToken, 'GET', '/v1/nodes');
        return (answer.nodes ?? []).filter((n) => (n.pipes ?? []).length > 0).length >= 2;
    });
    const application =
        await call(base, adminToken, 'POST', '/v1/applications', {name: 'browser-test'});
    check(application.api_key, `no api_key in ${JSON.stringify(application)}`);

    const out = path.resolve(args.out);
    mkdirSync(out, {recursive: true});
    rmSync(path.join(out, 'failure.png'), {force: true});
    const flags = [
        // Nothing here may reach beyond loopback.
        '--disable-background-networking', '--disable-component-update', '--no-first-run',
        '--no-default-browser-check', '--disable-default-apps', '--disable-sync',
        '--disable-extensions', '--disable-domain-reliability', '--disable-breakpad',
        '--disable-client-side-phishing-detection', '--metrics-recording-only',
        '--disable-features=Translate,OptimizationHints,MediaRouter,AutofillServerCommunication',
        '--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1',
        // No GPU here: canvases drawn and read in software, rather than
        // through an emulated GPU that costs more than the page itself.
        '--disable-gpu',
    ];
    // Chromium refuses to run as root with its sandbox.
    if (process.getuid && process.getuid() === 0) flags.push('--no-sandbox');
    browser = await chromium.launch({executablePath: args.chromium, headless: true, args: flags});
    page = await browser.newPage({viewport: {width: 1500, height: 680}});
    const pageErrors = [];
    page.on('pageerror', (e) => pageErrors.push(e.message));
    page.on('console', (m) => {
        if (m.type() === 'error') log('page console:', m.text());
    });

    await page.goto(base + '/');
    await page.fill('#key', application.api_key);
    await page.click('#key-form button[type=submit]');
    check(await page.evaluate(() => localStorage.getItem('tessera.apiKey')) ===
              application.api_key,
          'the key is not remembered in localStorage');
    await waitFor(`config ${args.config} in the form`, frameMs, async () =>
        (await page.$$eval('#config option', (o) => o.map((x) => x.value))).includes(args.config));
    await page.selectOption('#config', args.config);
    await page.selectOption('#scene', args.scene);
    check(!(await page.isChecked('#continuous')), 'a new session is continuous by default');
    // Drawn at a lower quality while the camera moves; the still follows.
    await page.selectOption('#interactive', 'reduced');
    await page.click('#start');
    await page.waitForSelector('#view:not([hidden])', {timeout: frameMs});
    const id = await page.textContent('#view-id');
    log('session', id);
    await waitFor(`session ${id} listed`, frameMs, async () =>
        (await page.$$eval('#sessions tbody tr', (rows) => rows.map((r) => r.dataset.id)))
            .includes(id));
    // The calendar: the session on its pipes' rows, then a reservation made
    // through the form (tomorrow, so that it takes nothing from this test),
    // drawn before it is asked for, then listed, guaranteed and drawn.
    await waitFor(`session ${id} on the calendar`, frameMs, async () =>
        (await page.$$eval('#calendar .calendar-bar.session', (bars) =>
            bars.map((b) => b.textContent))).some((t) => t.startsWith(id)));
    const tomorrow = new Date(Date.now() + 86_400_000);
    const local = (d) => new Date(d - d.getTimezoneOffset() * 60_000).toISOString().slice(0, 16);
    await page.fill('#reserve-pipes', '2');
    await page.fill('#reserve-start', local(tomorrow));
    await page.fill('#reserve-end', local(new Date(tomorrow.getTime() + 3_600_000)));
    await page.selectOption('#calendar-span', '86400000');
    check((await page.$$eval('#calendar .calendar-bar.draft', (b) => b.length)) === 1,
          'the reservation being made is not drawn');
    await page.click('#reserve');
    await waitFor('the reservation listed', frameMs, async () =>
        (await page.$$eval('#reservations tbody tr', (rows) => rows.length)) === 1);
    check((await page.$$eval('#calendar .calendar-bar.reservation', (b) => b.length)) === 1,
          'the reservation is not on the calendar');
    check((await page.textContent('#reservations tbody tr td:nth-child(7)')) === 'yes',
          'the reservation does not say it is guaranteed');

    // A frame: the canvas opaque, and more than a handful of colors, which
    // a blank or single-color canvas does not have.
    const first = await waitFor('a frame on the canvas', frameMs, async () => {
        const p = await canvasPixels(page, '#frame');
        return p.opaque === p.width * p.height && p.colors > 16 ? p : null;
    });
    log(`frame ${await frameNumber(page)}: ${first.width}x${first.height}, ${first.colors} colors`);
    // The session renders when the camera moves only, so a frame after
    // the drag below is the drag's. A continuous session would push frames
    // as fast as its workers render them, more than a page on a busy
    // machine takes in while it answers the test.
    const rest = first;
    const restFrame = await frameNumber(page);
    await page.screenshot({path: path.join(out, 'page.png')});

    // The calendar's form scrolled the page: the canvas in view again.
    await page.locator('#frame').scrollIntoViewIfNeeded();
    const box = await page.locator('#frame').boundingBox();
    const cx = box.x + box.width / 2;
    const cy = box.y + box.height / 2;
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx + box.width / 4, cy + box.height / 10, {steps: 8});
    await page.mouse.up();
    const moved = await waitFor('a different frame after the drag', frameMs, async () => {
        if ((await frameNumber(page)) <= restFrame) return null;
        const p = await canvasPixels(page, '#frame');
        // The synthetic pattern moves everywhere; a rendered model over a
        // plain background changes in its own blocks only, a few percent
        // of the view at the least.
        return changedFraction(rest, p) > 0.02 ? p : null;
    });
    log(`after the drag, frame ${await frameNumber(page)} (was ${restFrame}): ` +
        `${(100 * changedFraction(rest, moved)).toFixed(1)} % of blocks changed`);
    // Once the camera rests, the session draws its still by itself and
    // the page says so.
    const movedFrame = await frameNumber(page);
    const stillFrame = await waitFor('the still after the drag', frameMs, async () => {
        const frame = await frameNumber(page);
        return frame > movedFrame && (await page.textContent('#quality')) === 'still' ? frame : null;
    });
    const stats = await call(base, application.api_key, 'GET', `/v1/sessions/${id}/stats`);
    const drawn = (stats.frames ?? []).map((f) => `${f.frame}${f.interactive ? ' moving' : ''}`);
    check((stats.frames ?? []).some((f) => f.interactive),
          `no frame drawn at the interactive quality: ${drawn.join(', ')}`);
    log(`still: frame ${stillFrame}; frames ${drawn.join(', ')}`);
    await page.screenshot({path: path.join(out, 'orbit.png')});

    // The wheel zooms, a shift-drag pans: each a new frame, another picture.
    const changedBy = async (what, act) => {
        const frame = await frameNumber(page);
        const was = await canvasPixels(page, '#frame');
        await act();
        return waitFor(`a different frame after ${what}`, frameMs, async () => {
            if ((await frameNumber(page)) <= frame) return null;
            const p = await canvasPixels(page, '#frame');
            return changedFraction(was, p) > 0.02 ? p : null;
        });
    };
    await changedBy('the wheel', async () => {
        await page.mouse.move(cx, cy);
        await page.mouse.wheel(0, -300);
    });
    await changedBy('a shift-drag', async () => {
        await page.keyboard.down('Shift');
        await page.mouse.move(cx, cy);
        await page.mouse.down();
        await page.mouse.move(cx + box.width / 8, cy - box.height / 8, {steps: 4});
        await page.mouse.up();
        await page.keyboard.up('Shift');
    });
    log(`zoomed and panned: frame ${await frameNumber(page)}`);

    await page.check('#overlay-toggle');
    const overlay = await waitFor('the tile overlay drawn', frameMs, async () => {
        const p = await canvasPixels(page, '#overlay');
        return p.opaque > 0 || p.colors > 1 ? p : null;
    });
    // 2D-2 splits the destination into a left and a right half, each
    // channel's tile in its own color.
    const halves = await page.$eval('#overlay', (canvas) => {
        const c = canvas.getContext('2d');
        const at = (x, y) => [...c.getImageData(x, y, 1, 1).data];
        const y = Math.round(canvas.height / 2);
        return {left: at(Math.round(canvas.width / 4), y),
                right: at(Math.round((3 * canvas.width) / 4), y)};
    });
    log('overlay', overlay.width, 'x', overlay.height, 'left', halves.left, 'right', halves.right);
    if (args.config.startsWith('2D-2')) {
        check(halves.left[3] > 0 && halves.right[3] > 0,
              `a half without a tile: ${JSON.stringify(halves)}`);
        check(halves.left.slice(0, 3).join() !== halves.right.slice(0, 3).join(),
              `both tiles in one color: ${JSON.stringify(halves)}`);
    }
    const rows = await page.$$eval('#channel-stats tbody tr', (r) => r.length);
    check(rows >= 2, `the channel table has ${rows} rows, expected a channel and the frame`);
    // Each channel's own stages: one that sends its pixels has a readback.
    const readbacks = await page.$$eval('#channel-stats tbody tr:not(.total)',
                                        (r) => r.map((row) => row.cells[3].textContent));
    check(readbacks.some((t) => /^\d/.test(t)), `no channel's readback: ${readbacks.join(', ')}`);
    await page.screenshot({path: path.join(out, 'overlay.png')});

    check(await page.isHidden('#error'),
          `the page shows an error: ${await page.textContent('#error-text')}`);
    check(pageErrors.length === 0, `errors in the page: ${pageErrors.join('; ')}`);
    log('transport', await page.textContent('#transport'));

    // Where the WebSocket fails, the page pulls frames instead; the key is
    // still there after a reload.
    await page.routeWebSocket(/\/ws\?/, (ws) => ws.close({code: 1011, reason: 'refused'}));
    await page.reload();
    await waitFor(`session ${id} listed after the reload`, frameMs, async () =>
        (await page.$$eval('#sessions tbody tr', (rows) => rows.map((r) => r.dataset.id)))
            .includes(id));
    await page.click(`#sessions tbody tr[data-id="${id}"] button:has-text("View")`);
    await waitFor('frames pulled', frameMs, async () =>
        (await page.textContent('#transport')) === 'polling');
    await waitFor('a pulled frame on the canvas', frameMs, async () => {
        const p = await canvasPixels(page, '#frame');
        return p.opaque === p.width * p.height && p.colors > 16;
    });
    log('pulled frame', await frameNumber(page), await page.textContent('#error-text'));

    // A link with the key and the session (what the demo prints) opens
    // its view in a browser that has no key yet, and leaves no key in sight.
    const linked = await browser.newPage({viewport: {width: 1500, height: 680}});
    await linked.goto(`${base}/#key=${application.api_key}&session=${id}`);
    await linked.waitForSelector('#view:not([hidden])', {timeout: frameMs});
    check((await linked.textContent('#view-id')) === id, 'the linked session is not in view');
    check(!linked.url().includes(application.api_key), `the key stays in the URL ${linked.url()}`);
    check(await linked.evaluate(() => localStorage.getItem('tessera.apiKey')) ===
              application.api_key,
          'the linked key is not remembered');
    await waitFor('a frame on the linked page', frameMs, async () => {
        const p = await canvasPixels(linked, '#frame');
        return p.opaque === p.width * p.height && p.colors > 16;
    });
    await linked.close();

    // Deleting from the list closes the view and the session.
    await page.click(`#sessions tbody tr[data-id="${id}"] button:has-text("Delete")`);
    await page.waitForSelector('#view', {state: 'hidden', timeout: frameMs});
    const sessions = await call(base, application.api_key, 'GET', '/v1/sessions');
    const state = (sessions.sessions ?? []).find((s) => s.id === id)?.state;
    check(state === 'closed', `session ${id} is ${state} after Delete, expected closed`);
}

await runTest('page_test', {
    totalMs,
    run,
    stop,
    page: () => page,
    failureFile: path.join(path.resolve(args.out), 'failure.png'),
});
