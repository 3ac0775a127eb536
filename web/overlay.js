// What each channel contributed to the frame in view, color-coded over the
// image as the paper's Fig. 15: the tile each channel drew (sort-first) and,
// where channels split the data (sort-last), a bar per channel with its range.

// Golden-angle hues: neighbouring channels get colors far apart, however
// many there are.
export function channelColor(index, alpha = 1) {
    return `hsla(${(index * 137.508) % 360}, 85%, 55%, ${alpha})`;
}

// Channel names in a stable order, so that a channel keeps its color from
// frame to frame and between the overlay, the table and the plot.
export function channelOrder(shares) {
    return [...new Set(shares.map((s) => s.channel))].sort();
}

// The shares one image shows: those of its destination, and of a stereo
// destination the left eye, which is the one the stream carries.
export function sharesShown(shares, destination = 0) {
    const mine = shares.filter((s) => (s.destination ?? 0) === destination);
    const left = mine.filter((s) => s.eye === 'EYE_LEFT');
    return left.length ? left : mine.filter((s) => s.eye !== 'EYE_RIGHT');
}

const isWhole = (range) => (range?.start ?? 0) === 0 && (range?.end ?? 1) === 1;

const formatFraction = (x) => Number(x.toFixed(3)).toString();

// Text on a dark box, legible over any image.
function label(context, text, x, y, font, color) {
    const pad = Math.round(font / 5);
    context.fillStyle = 'rgba(0, 0, 0, 0.65)';
    context.fillRect(x - pad, y - pad, context.measureText(text).width + 2 * pad, font + 2 * pad);
    context.fillStyle = color;
    context.fillText(text, x, y);
}

// Draws the shares onto `context`'s canvas. Viewports are in the pixels of
// the destination as that frame drew it, which is smaller than the canvas
// for a frame drawn at an interactive quality: the shares together cover
// the destination, so their extent is its size, scaled to the canvas.
// Viewports count rows from the bottom, the canvas from the top.
export function drawOverlay(context, shares, channels) {
    const {width, height} = context.canvas;
    context.clearRect(0, 0, width, height);
    const extent = (axis, size) =>
        Math.max(1, ...shares.map((s) => (s.viewport?.[axis] ?? 0) + (s.viewport?.[size] ?? 0)));
    const sx = width / extent('x', 'w');
    const sy = height / extent('y', 'h');
    const line = Math.max(2, Math.round(width / 320));
    const font = Math.max(12, Math.round(height / 32));
    context.font = `${font}px system-ui, sans-serif`;
    context.textBaseline = 'top';
    for (const share of shares) {
        const index = channels.indexOf(share.channel);
        const v = share.viewport ?? {};
        const x = (v.x ?? 0) * sx;
        const w = (v.w ?? 0) * sx;
        const h = (v.h ?? 0) * sy;
        const top = height - (v.y ?? 0) * sy - h;
        context.strokeStyle = channelColor(index, 0.95);
        context.lineWidth = line;
        if (isWhole(share.range)) {
            context.fillStyle = channelColor(index, 0.25);
            context.fillRect(x, top, w, h);
            context.strokeRect(x + line / 2, top + line / 2, w - line, h - line);
            label(context, share.channel, x + 2 * line, top + 2 * line, font,
                  channelColor(index, 1));
        } else {
            // Channels of a data split often draw the same viewport: each
            // outline inset by its index stays visible, and the bars below
            // name them.
            const inset = line / 2 + index * 2 * line;
            context.setLineDash([4 * line, 2 * line]);
            context.strokeRect(x + inset, top + inset, w - 2 * inset, h - 2 * inset);
            context.setLineDash([]);
        }
    }
    const ranged = shares.filter((s) => !isWhole(s.range));
    if (ranged.length) drawRanges(context, ranged, channels, font, line);
}

// One bar per channel along the bottom: the whole data set from 0 to 1,
// the channel's range filled in its color.
function drawRanges(context, shares, channels, font, line) {
    const {width, height} = context.canvas;
    const row = Math.round(font * 1.6);
    const labelWidth = Math.round(font * 9);
    const margin = 2 * line;
    const boxHeight = row * shares.length + margin;
    const boxTop = height - boxHeight - margin;
    context.fillStyle = 'rgba(0, 0, 0, 0.6)';
    context.fillRect(margin, boxTop, width - 2 * margin, boxHeight);
    const barLeft = margin + labelWidth;
    const barWidth = width - barLeft - 3 * margin;
    shares.forEach((share, i) => {
        const index = channels.indexOf(share.channel);
        const start = share.range?.start ?? 0;
        const end = share.range?.end ?? 1;
        const top = boxTop + margin + i * row;
        label(context, `${share.channel} [${formatFraction(start)} ${formatFraction(end)}]`,
              2 * margin, top, font, channelColor(index, 1));
        context.fillStyle = 'rgba(255, 255, 255, 0.2)';
        context.fillRect(barLeft, top, barWidth, font);
        context.fillStyle = channelColor(index, 0.9);
        context.fillRect(barLeft + start * barWidth, top, (end - start) * barWidth, font);
    });
}
