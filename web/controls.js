// Pointer, wheel and touch input on the live view, turned into the camera's
// three motions: orbit (degrees), pan (pixels) and zoom (a factor).

// As VTK's trackball camera: a drag across the whole view turns 200 degrees.
const orbitDegreesAcross = 200;
// One wheel notch (100 pixels of delta in Chromium) moves 10 % closer.
const zoomPerNotch = 1.1;
const pixelsPerNotch = 100;
// Wheel deltas in lines and pages, as Firefox sends them, in pixels.
const pixelsPerLine = 33;
const pixelsPerPage = 800;

function wheelPixels(event) {
    if (event.deltaMode === WheelEvent.DOM_DELTA_LINE) return event.deltaY * pixelsPerLine;
    if (event.deltaMode === WheelEvent.DOM_DELTA_PAGE) return event.deltaY * pixelsPerPage;
    return event.deltaY;
}

// Calls `orbit(azimuth, elevation)`, `pan(dx, dy, viewHeight)` and
// `zoom(factor)` as the user drags (shift or right button: pan), turns the
// wheel, or touches (one finger orbits, two pinch to zoom). Returns a
// function that detaches the handlers.
export function attachControls(element, {orbit, pan, zoom}) {
    const pointers = new Map();  // pointerId -> {x, y}
    let panning = false;
    let pinch = null;            // the distance between two touches

    const distance = () => {
        const [a, b] = [...pointers.values()];
        return Math.hypot(a.x - b.x, a.y - b.y);
    };

    const down = (event) => {
        element.setPointerCapture(event.pointerId);
        pointers.set(event.pointerId, {x: event.clientX, y: event.clientY});
        panning = pointers.size === 1 && (event.shiftKey || event.button === 2);
        pinch = pointers.size === 2 ? distance() : null;
        event.preventDefault();
    };

    const move = (event) => {
        const last = pointers.get(event.pointerId);
        if (!last) return;
        const dx = event.clientX - last.x;
        const dy = event.clientY - last.y;
        pointers.set(event.pointerId, {x: event.clientX, y: event.clientY});
        if (pointers.size === 2) {
            const now = distance();
            if (pinch > 0 && now > 0) zoom(now / pinch);
            pinch = now;
        } else if (pointers.size === 1 && (dx || dy)) {
            const {clientWidth: w, clientHeight: h} = element;
            if (panning) {
                pan(dx, dy, h);
            } else {
                orbit(-dx * orbitDegreesAcross / w, dy * orbitDegreesAcross / h);
            }
        }
        event.preventDefault();
    };

    const up = (event) => {
        pointers.delete(event.pointerId);
        pinch = pointers.size === 2 ? distance() : null;
        if (pointers.size === 0) panning = false;
    };

    const wheel = (event) => {
        zoom(zoomPerNotch ** (-wheelPixels(event) / pixelsPerNotch));
        event.preventDefault();
    };

    const menu = (event) => event.preventDefault();

    element.addEventListener('pointerdown', down);
    element.addEventListener('pointermove', move);
    element.addEventListener('pointerup', up);
    element.addEventListener('pointercancel', up);
    element.addEventListener('wheel', wheel, {passive: false});
    // The right button pans, so it opens no menu.
    element.addEventListener('contextmenu', menu);
    return () => {
        element.removeEventListener('pointerdown', down);
        element.removeEventListener('pointermove', move);
        element.removeEventListener('pointerup', up);
        element.removeEventListener('pointercancel', up);
        element.removeEventListener('wheel', wheel);
        element.removeEventListener('contextmenu', menu);
    };
}
