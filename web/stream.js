// The frames of one session as decoded bitmaps: pushed over the session's
// WebSocket, or, where that cannot be had, pulled with frame.jpg?after=N.
// Over the WebSocket the page acknowledges each frame once it is drawn
// ({"ack":N}): the server sends the next only then (or after a second
// without an ack), since a page cannot otherwise push back on a socket.

// A pull waits this long on the server for a newer frame; a session at rest
// answers 504 after it and the page asks again.
const pollWaitMs = 5000;
// After a failed pull the page waits before the next, so that a server in
// trouble is not asked in a tight loop.
const pollRetryMs = 1000;

// One WebSocket message: [4-byte big-endian length n][n bytes of JSON
// header][the image bytes].
export function parseMessage(buffer) {
    if (buffer.byteLength < 4) {
        throw new Error(`frame message of ${buffer.byteLength} bytes, expected at least 4`);
    }
    const n = new DataView(buffer).getUint32(0, false);
    if (4 + n > buffer.byteLength) {
        throw new Error(`frame message header of ${n} bytes in a message of ${buffer.byteLength}`);
    }
    const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, n)));
    const type = header.format === 'png' ? 'image/png' : 'image/jpeg';
    return {header, blob: new Blob([new Uint8Array(buffer, 4 + n)], {type})};
}

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

// Opens the frames of session `id`. `onFrame({frame, bitmap, width, height,
// still, seconds})` gets each decoded frame, newest only when decoding lags;
// `onError(error)` every failure; `onTransport(name)` 'websocket' or
// 'polling' as it changes.
export function openStream(api, id, {onFrame, onError, onTransport, quality}) {
    let closed = false;
    let transport = null;
    let socket = null;
    const abort = new AbortController();

    const setTransport = (name) => {
        transport = name;
        onTransport(name);
    };

    // Decodes one frame at a time; a frame that arrives meanwhile replaces
    // the one waiting, unparsed, so a slow page spends nothing on frames it
    // never shows and shows the newest. `done`, where there is one, is
    // called once the frame is drawn or failed to be.
    let decoding = false;
    let waiting = null;  // () => {header, blob, done}
    const deliver = async (unpack) => {
        waiting = unpack;
        if (decoding) return;
        decoding = true;
        let header = null;
        try {
            while (waiting && !closed) {
                const next = waiting();
                waiting = null;
                header = next.header;
                try {
                    const bitmap = await createImageBitmap(next.blob);
                    if (closed) {
                        bitmap.close();
                        break;
                    }
                    onFrame({...next.header, bitmap});
                } finally {
                    next.done?.();
                }
            }
        } catch (e) {
            waiting = null;
            onError(new Error(`frame ${header?.frame ?? '(unreadable)'}: ${e.message}`));
        } finally {
            decoding = false;
        }
    };

    const poll = async () => {
        setTransport('polling');
        let after = null;
        while (!closed) {
            try {
                const got = await api.frame(id, after, pollWaitMs, abort.signal);
                if (!got || closed) continue;
                after = got.frame;
                await deliver(() => ({header: {frame: got.frame, still: true}, blob: got.blob}));
            } catch (e) {
                if (closed) return;
                onError(e);
                // A session gone or ended has no more frames to wait for.
                if (e.code === 'not_found' || e.code === 'failed_precondition' ||
                    e.code === 'unauthenticated') {
                    return;
                }
                await sleep(pollRetryMs);
            }
        }
    };

    const connect = () => {
        let opened = false;
        try {
            socket = new WebSocket(api.socketUrl(id));
        } catch (e) {
            onError(new Error(`WebSocket: ${e.message}; pulling frames instead`));
            poll();
            return;
        }
        socket.binaryType = 'arraybuffer';
        socket.onopen = () => {
            opened = true;
            setTransport('websocket');
            if (quality) socket.send(JSON.stringify({quality}));
        };
        socket.onmessage = (event) => {
            if (typeof event.data === 'string') {
                // The server speaks text only to say what went wrong.
                let body = null;
                try {
                    body = JSON.parse(event.data);
                } catch (e) {
                    onError(new Error(`WebSocket: ${event.data.slice(0, 200)}`));
                    return;
                }
                onError(new Error(
                    `WebSocket: ${body.message ?? body.error ?? event.data.slice(0, 200)}`));
                return;
            }
            const data = event.data;
            const sent = socket;
            deliver(() => {
                const message = parseMessage(data);
                // At the display refresh after the drawing: a frame is shown
                // then, and a page cannot show more frames than its display
                // refreshes (nor any while hidden, when the server's ack
                // timeout sends one a second).
                const ack = () => requestAnimationFrame(() => {
                    if (sent.readyState === WebSocket.OPEN) {
                        sent.send(JSON.stringify({ack: message.header.frame}));
                    }
                });
                return {...message, done: ack};
            });
        };
        socket.onclose = (event) => {
            socket = null;
            if (closed) return;
            // A server without the WebSocket refuses the upgrade: the page
            // pulls instead, and says so in its transport readout only.
            if (opened) {
                onError(new Error(`WebSocket closed (${event.code}${
                    event.reason ? ': ' + event.reason : ''}); pulling frames instead`));
            }
            poll();
        };
    };

    connect();

    return {
        get transport() { return transport; },
        // Sends a message over the WebSocket; false when frames are pulled
        // and the caller must take the HTTP way.
        send(message) {
            if (transport !== 'websocket' || !socket || socket.readyState !== WebSocket.OPEN) {
                return false;
            }
            socket.send(JSON.stringify(message));
            return true;
        },
        close() {
            closed = true;
            abort.abort();
            if (socket) socket.close(1000, 'view closed');
        },
    };
}
