// The web page in headless Firefox (Debian's firefox-esr, driven over
// WebDriver BiDi by puppeteer-core) against a real tessera-server with
// synthetic local workers: a link with a key and a session opens its live
// view, a frame arrives over the WebSocket, a drag orbits the camera and
// changes it, the wheel zooms, the tile overlay draws. What the Chromium
// test checks beyond this (the forms, the key's life, polling) is the
// page's own logic and does not depend on the browser.
//
//   node firefox_test.mjs --bin BUILD/bin --source SOURCE_DIR --out BUILD/browser
import {mkdirSync} from 'node:fs';
import path from 'node:path';
import {parseArgs} from 'node:util';

import {call, canvasPixels, changedFraction, check, log, runTest, startServer, stopGroup,
        waitFor} from './harness.mjs';

const {values: args} = parseArgs({
    options: {
        bin: {type: 'string'},
        source: {type: 'string'},
        out: {type: 'string'},
        firefox: {type: 'string', default: '/usr/bin/firefox-esr'},
    },
});
for (const name of ['bin', 'source', 'out']) {
    if (!args[name]) {
        console.error(`firefox_test: --${name} missing; usage: node firefox_test.mjs --bin DIR ` +
                      '--source DIR --out DIR');
        process.exit(2);
    }
}

let puppeteer;
try {
    ({default: puppeteer} = await import('puppeteer-core'));
} catch (e) {
    console.error('firefox_test: cannot load puppeteer-core (' + e.message + '); run ' +
                  'deploy/install-deps.sh, which runs npm ci --prefix tests/browser');
    process.exit(1);
}

// Inside ctest's 150 s, as the Chromium test.
const totalMs = 110_000;
const startMs = 40_000;
const frameMs = 20_000;
const adminToken = 'firefox-test-admin-token';

const started = [];
let browser = null;
let page = null;

async function stop() {
    if (browser) {
        await browser.close().catch((e) => log('closing the browser:', e.message));
        browser = null;
    }
    for (const child of started.splice(0)) await stopGroup(child);
}

const text = (selector) => page.$eval(selector, (e) => e.textContent);
const opaqueFrame = async () => {
    const p = await canvasPixels(page, '#frame');
    return p.opaque === p.width * p.height && p.colors > 16 ? p : null;
};

async function run() {
    const base = await startServer({...args, backend: 'synthetic', adminToken, startMs, started});
    log('server at', base);
    await waitFor('two nodes with pipes', startMs, async () => {
        const answer = await call(base, adminToken, 'GET', '/v1/nodes');
        return (answer.nodes ?? []).filter((n) => (n.pipes ?? []).length > 0).length >= 2;
    });
    const application =
        await call(base, adminToken, 'POST', '/v1/applications', {name: 'firefox-test'});
    const session = await call(base, application.api_key, 'POST', '/v1/sessions',
                               {config: '2D-2', scene: 'sphere', width: 480, height: 360});
    const out = path.resolve(args.out);
    mkdirSync(out, {recursive: true});

    browser = await puppeteer.launch({
        browser: 'firefox',
        executablePath: args.firefox,
        headless: true,
        // Beyond what the automation profile turns off already: the probes
        // Firefox sends at start to learn whether it is online.
        extraPrefsFirefox: {
            'network.captive-portal-service.enabled': false,
            'network.connectivity-service.enabled': false,
            'browser.region.network.url': '',
        },
    });
    log('browser', await browser.version());
    page = await browser.newPage();
    await page.setViewport({width: 1500, height: 680});
    const pageErrors = [];
    page.on('pageerror', (e) => pageErrors.push(e.message));

    await page.goto(`${base}/#key=${application.api_key}&session=${session.id}`);
    await page.waitForSelector('#view:not([hidden])', {timeout: frameMs});
    check((await text('#view-id')) === session.id, 'the linked session is not in view');
    const first = await waitFor('a frame on the canvas', frameMs, opaqueFrame);
    await waitFor('frames over the WebSocket', frameMs,
                  async () => (await text('#transport')) === 'websocket');
    const frameNumber = async () => Number(await text('#frame-number'));
    log(`frame ${await frameNumber()}: ${first.width}x${first.height}, ${first.colors} colors`);
    await page.screenshot({path: path.join(out, 'firefox.png')});

    const box = await (await page.$('#frame')).boundingBox();
    const cx = box.x + box.width / 2;
    const cy = box.y + box.height / 2;
    const changedBy = async (what, act) => {
        const frame = await frameNumber();
        const was = await canvasPixels(page, '#frame');
        await act();
        return waitFor(`a different frame after ${what}`, frameMs, async () => {
            if ((await frameNumber()) <= frame) return null;
            const p = await canvasPixels(page, '#frame');
            return changedFraction(was, p) > 0.02 ? p : null;
        });
    };
    await changedBy('a drag', async () => {
        await page.mouse.move(cx, cy);
        await page.mouse.down();
        await page.mouse.move(cx + box.width / 4, cy + box.height / 8, {steps: 8});
        await page.mouse.up();
    });
    await changedBy('the wheel', async () => {
        await page.mouse.move(cx, cy);
        await page.mouse.wheel({deltaY: -300});
    });
    log(`orbited and zoomed: frame ${await frameNumber()}`);

    await page.click('#overlay-toggle');
    await waitFor('the tile overlay drawn', frameMs, async () => {
        const p = await canvasPixels(page, '#overlay');
        return p.opaque > 0 || p.colors > 1;
    });
    await page.screenshot({path: path.join(out, 'firefox-overlay.png')});
    check(await page.$eval('#error', (e) => e.hidden), `the page shows an error: ${
        await text('#error-text')}`);
    check(pageErrors.length === 0, `errors in the page: ${pageErrors.join('; ')}`);
}

await runTest('firefox_test', {
    totalMs,
    run,
    stop,
    page: () => page,
    failureFile: path.join(path.resolve(args.out), 'firefox-failure.png'),
});
