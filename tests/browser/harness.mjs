// What the browser tests share: a real tessera-server started and stopped
// with its workers, calls of its API, bounded waits, and the canvas read
// back and compared. Both Playwright's and Puppeteer's pages answer $eval.
import {spawn} from 'node:child_process';
import path from 'node:path';

export function log(...parts) {
    console.log(`[${(performance.now() / 1000).toFixed(1)} s]`, ...parts);
}

export async function waitFor(what, timeoutMs, probe, everyMs = 100) {
    const deadline = performance.now() + timeoutMs;
    let last;
    for (;;) {
        try {
            const value = await probe();
            if (value) return value;
        } catch (e) {
            last = e;
        }
        if (performance.now() > deadline) {
            throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}` +
                            (last ? ` (last error: ${last.message})` : ''));
        }
        await new Promise((resolve) => setTimeout(resolve, everyMs));
    }
}

// Starts the server in a process group of its own, so that stopping the
// group also stops the workers it started; `started` gets the process.
// Resolves to the server's base URL.
export function startServer({bin, source, backend, adminToken, startMs, started}) {
    const child = spawn(path.join(bin, 'tessera-server'), [
        '--workers', 'tcp://127.0.0.1:0', '--listen', '127.0.0.1:0',
        '--local-workers', '2', '--local-backend', backend,
        '--admin-token', adminToken,
        '--configs', path.join(source, 'configs'),
        '--web', path.join(source, 'web'),
        '--log-level', 'warn',
    ], {detached: true, stdio: ['ignore', 'pipe', 'pipe']});
    started.push(child);
    child.stderr.on('data', (d) => process.stderr.write(`server: ${d}`));
    return new Promise((resolve, reject) => {
        let out = '';
        const timer = setTimeout(
            () => reject(new Error(`the server printed no http line in ${startMs} ms: ${out}`)),
            startMs);
        child.on('error', (e) => reject(new Error(`cannot start tessera-server: ${e.message}`)));
        child.on('exit', (code, signal) => reject(
            new Error(`tessera-server exited (${code ?? signal}) before it listened: ${out}`)));
        child.stdout.on('data', (d) => {
            out += d;
            const m = out.match(/^http: (http:\/\/\S+)$/m);
            if (m) {
                clearTimeout(timer);
                resolve(m[1]);
            }
        });
    });
}

export async function stopGroup(child) {
    if (child.exitCode !== null || child.signalCode !== null) return;
    const exited = new Promise((resolve) => child.once('exit', resolve));
    try {
        process.kill(-child.pid, 'SIGTERM');
    } catch (e) {
        return;
    }
    const timer = new Promise((resolve) => setTimeout(() => resolve('late'), 5000));
    if ((await Promise.race([exited, timer])) === 'late') {
        try {
            process.kill(-child.pid, 'SIGKILL');
        } catch (e) {
            // Gone between the wait and the kill.
        }
        await exited;
    }
}

export async function call(base, token, method, route, body) {
    const response = await fetch(base + route, {
        method,
        headers: {
            'Authorization': `Bearer ${token}`,
            ...(body ? {'Content-Type': 'application/json'} : {}),
        },
        body: body ? JSON.stringify(body) : undefined,
    });
    const text = await response.text();
    if (!response.ok) throw new Error(`${method} ${route}: HTTP ${response.status} ${text}`);
    return JSON.parse(text);
}

export function check(condition, message) {
    if (!condition) throw new Error(message);
}

// The canvas's pixels as the page holds them, summarized in the page:
// how many are opaque, how many colors, and a fingerprint per 8x8 block so
// that two snapshots compare without shipping every pixel.
export async function canvasPixels(page, selector) {
    return page.$eval(selector, (canvas) => {
        const {width, height} = canvas;
        const data = canvas.getContext('2d').getImageData(0, 0, width, height).data;
        let opaque = 0;
        const colors = new Set();
        const blocks = [];
        for (let by = 0; by < height; by += 8) {
            for (let bx = 0; bx < width; bx += 8) {
                let sum = 0;
                for (let y = by; y < Math.min(by + 8, height); ++y) {
                    for (let x = bx; x < Math.min(bx + 8, width); ++x) {
                        const i = 4 * (y * width + x);
                        sum += data[i] + 3 * data[i + 1] + 7 * data[i + 2];
                    }
                }
                blocks.push(sum);
            }
        }
        for (let i = 0; i < data.length; i += 4) {
            if (data[i + 3] === 255) ++opaque;
            if (colors.size < 1024) colors.add((data[i] << 16) | (data[i + 1] << 8) | data[i + 2]);
        }
        return {width, height, opaque, colors: colors.size, blocks};
    });
}

// The fraction of blocks whose sum moved by more than JPEG noise: each
// block sums 64 pixels of weight 11, and a re-encoded still block moves by
// far less than one level per pixel.
export function changedFraction(a, b) {
    check(a.blocks.length === b.blocks.length,
          `canvas changed size: ${a.width}x${a.height} -> ${b.width}x${b.height}`);
    let changed = 0;
    for (let i = 0; i < a.blocks.length; ++i) {
        if (Math.abs(a.blocks[i] - b.blocks[i]) > 64 * 11) ++changed;
    }
    return changed / a.blocks.length;
}

// Runs a test's `run` within `totalMs`, `stop` after it whatever happened
// (also on a timeout or a signal), a screenshot of `page()` to `failureFile`
// when it failed; exits the process with the outcome.
export async function runTest(name, {totalMs, run, stop, page, failureFile}) {
    let failed = false;
    const overall = setTimeout(() => {
        console.error(`${name}: over ${totalMs} ms, stopping`);
        stop().finally(() => process.exit(1));
    }, totalMs);
    for (const signal of ['SIGINT', 'SIGTERM']) {
        process.on(signal, () => stop().finally(() => process.exit(1)));
    }
    try {
        await run();
        log('passed');
    } catch (e) {
        failed = true;
        console.error(`${name} failed:`, e.stack ?? e.message);
        const shown = page();
        if (shown) {
            await shown.screenshot({path: failureFile})
                .then(() => console.error('page at the failure:', failureFile),
                      (s) => log('no screenshot:', s.message));
        }
    } finally {
        await stop();
        clearTimeout(overall);
    }
    process.exit(failed ? 1 : 0);
}
