// The camera of the session in view: the user's motions gathered while a
// request is under way and sent as one, so that a fast drag never queues
// more requests than the server renders frames.

// The projection is the config's wall, which the page does not see; the
// sample configs' walls are 1.024 high one unit in front of the eye, so a
// pixel of the view spans about distance * 1.024 / height at the focal point.
const wallHeightAtUnitDistance = 1.024;

const sub = (a, b) => ({x: a.x - b.x, y: a.y - b.y, z: a.z - b.z});
const add = (a, b) => ({x: a.x + b.x, y: a.y + b.y, z: a.z + b.z});
const scale = (a, s) => ({x: a.x * s, y: a.y * s, z: a.z * s});
const dot = (a, b) => a.x * b.x + a.y * b.y + a.z * b.z;
const cross = (a, b) => ({
    x: a.y * b.z - a.z * b.y,
    y: a.z * b.x - a.x * b.z,
    z: a.x * b.y - a.y * b.x,
});
const unit = (a) => scale(a, 1 / Math.sqrt(dot(a, a)));
const vec = (v) => ({x: v?.x ?? 0, y: v?.y ?? 0, z: v?.z ?? 0});

// The camera moved in its view plane by (dx, dy) pixels of a view `height`
// pixels high: position and focal point together, so that the scene follows
// the pointer.
export function panned(camera, dx, dy, height) {
    const position = vec(camera.position);
    const focal = vec(camera.focal_point);
    const toFocal = sub(focal, position);
    const distance = Math.sqrt(dot(toFocal, toFocal));
    const forward = scale(toFocal, 1 / distance);
    const right = unit(cross(forward, vec(camera.view_up)));
    const up = cross(right, forward);
    const perPixel = distance * wallHeightAtUnitDistance / height;
    const shift = add(scale(right, -dx * perPixel), scale(up, dy * perPixel));
    return {position: add(position, shift), focal_point: add(focal, shift)};
}

export class CameraLink {
    // `stream` sends camera deltas over the WebSocket when it has one.
    constructor(api, id, stream, onError) {
        this.api = api;
        this.id = id;
        this.stream = stream;
        this.onError = onError;
        this.camera = null;  // as the server last answered; null: not known
        this.delta = {azimuth: 0, elevation: 0, zoom: 1};
        this.pan = null;     // {dx, dy, height} pixels not yet sent
        this.busy = false;
    }

    orbit(azimuth, elevation) {
        this.delta.azimuth += azimuth;
        this.delta.elevation += elevation;
        this.pump();
    }

    zoom(factor) {
        this.delta.zoom *= factor;
        this.pump();
    }

    move(dx, dy, height) {
        this.pan = {dx: (this.pan?.dx ?? 0) + dx, dy: (this.pan?.dy ?? 0) + dy, height};
        this.pump();
    }

    takeDelta() {
        const {azimuth, elevation, zoom} = this.delta;
        this.delta = {azimuth: 0, elevation: 0, zoom: 1};
        const out = {};
        if (azimuth) out.azimuth = azimuth;
        if (elevation) out.elevation = elevation;
        if (zoom !== 1) out.zoom = zoom;
        return out;
    }

    pending() {
        return this.pan !== null || this.delta.azimuth !== 0 || this.delta.elevation !== 0 ||
               this.delta.zoom !== 1;
    }

    async put(request) {
        this.camera = (await this.api.setCamera(this.id, request)).camera;
    }

    async pump() {
        if (this.busy) return;
        this.busy = true;
        try {
            while (this.pending()) {
                if (this.pan) {
                    // A pan sets the position, which the page computes from
                    // the camera as the server has it now: a WebSocket
                    // orbit leaves the page's copy stale, so it asks first.
                    if (!this.camera) {
                        await this.put(this.takeDelta());
                        continue;
                    }
                    const {dx, dy, height} = this.pan;
                    this.pan = null;
                    await this.put({...panned(this.camera, dx, dy, height), ...this.takeDelta()});
                    continue;
                }
                const delta = this.takeDelta();
                if (this.stream.send({camera: delta})) {
                    this.camera = null;
                    // One message per display frame is all a user can see.
                    await new Promise((resolve) => requestAnimationFrame(resolve));
                } else {
                    await this.put(delta);
                }
            }
        } catch (e) {
            this.delta = {azimuth: 0, elevation: 0, zoom: 1};
            this.pan = null;
            this.onError(e);
        } finally {
            this.busy = false;
        }
    }
}
