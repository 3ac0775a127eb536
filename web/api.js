// The control API as the page speaks it: JSON over fetch, the key as a
// bearer token, and every failure an ApiError carrying the server's message.

export class ApiError extends Error {
    constructor(status, code, message, field) {
        super(message);
        this.name = 'ApiError';
        this.status = status;
        this.code = code;
        this.field = field;
    }
}

// The error a failed response carries; a body that is not the API's
// {code, message} still says what came back.
async function errorOf(response, what) {
    const text = await response.text();
    try {
        const body = JSON.parse(text);
        if (typeof body.message === 'string') {
            const where = body.field ? ` (${body.field})` : '';
            return new ApiError(response.status, body.code, `${what}: ${body.message}${where}`,
                                body.field);
        }
    } catch (e) {
        if (!(e instanceof SyntaxError)) throw e;
    }
    return new ApiError(response.status, 'unknown',
                        `${what}: HTTP ${response.status} ${text.slice(0, 200)}`);
}

export class Api {
    constructor(key, base = '') {
        this.key = key;
        this.base = base;
    }

    async call(method, path, body) {
        const what = `${method} ${path}`;
        let response;
        try {
            response = await fetch(this.base + path, {
                method,
                headers: {
                    'Authorization': `Bearer ${this.key}`,
                    ...(body === undefined ? {} : {'Content-Type': 'application/json'}),
                },
                body: body === undefined ? undefined : JSON.stringify(body),
            });
        } catch (e) {
            throw new ApiError(0, 'unavailable', `${what}: ${e.message}`);
        }
        if (!response.ok) throw await errorOf(response, what);
        return response.json();
    }

    samples() { return this.call('GET', '/v1/samples'); }
    sessions() { return this.call('GET', '/v1/sessions'); }
    createSession(request) { return this.call('POST', '/v1/sessions', request); }
    deleteSession(id) { return this.call('DELETE', `/v1/sessions/${encodeURIComponent(id)}`); }
    nodes() { return this.call('GET', '/v1/nodes'); }
    reservations() { return this.call('GET', '/v1/reservations'); }
    createReservation(request) { return this.call('POST', '/v1/reservations', request); }
    deleteReservation(id) {
        return this.call('DELETE', `/v1/reservations/${encodeURIComponent(id)}`);
    }
    stats(id) { return this.call('GET', `/v1/sessions/${encodeURIComponent(id)}/stats`); }
    setCamera(id, request) {
        return this.call('PUT', `/v1/sessions/${encodeURIComponent(id)}/camera`, request);
    }

    // The first frame newer than `after` (the latest when it is null), as
    // {frame, blob}; null when none came within the wait.
    async frame(id, after, timeoutMs, signal) {
        const query = new URLSearchParams({timeout_ms: String(timeoutMs)});
        if (after !== null) query.set('after', String(after));
        const path = `/v1/sessions/${encodeURIComponent(id)}/frame.jpg?${query}`;
        const response = await fetch(this.base + path, {
            headers: {'Authorization': `Bearer ${this.key}`},
            cache: 'no-store',
            signal,
        });
        if (response.status === 504) return null;
        if (!response.ok) throw await errorOf(response, `GET ${path}`);
        const frame = Number(response.headers.get('Tessera-Frame'));
        return {frame, blob: await response.blob()};
    }

    // Where a browser reaches the session's WebSocket: it cannot set headers
    // there, so the key rides in the query.
    socketUrl(id) {
        const url = new URL(`${this.base}/v1/sessions/${encodeURIComponent(id)}/ws`,
                            window.location.href);
        url.protocol = url.protocol === 'https:' ? 'wss:' : 'ws:';
        url.searchParams.set('access_token', this.key);
        return url.toString();
    }
}
