// A small plot of the last frames: above, each frame's time and its draw
// stage; below, the load equalizer's splits, each child's share stacked
// from 0 to 1, so a moving boundary shows the equalizer at work.

// A split as text: "[x y w h] ..." for viewports (fractions of the parent),
// "[start end] ..." for ranges. Each child's share of the work: a
// viewport's area, a range's length.
export function splitShares(text) {
    const groups = [...text.matchAll(/\[([^\]]*)\]/g)].map(
        (m) => m[1].trim().split(/\s+/).map(Number));
    return groups.map((g) => {
        if (g.length === 4) return g[2] * g[3];
        if (g.length === 2) return g[1] - g[0];
        throw new Error(`split "${text}": a group of ${g.length} numbers, expected 2 or 4`);
    });
}

const axisColor = '#8a8f98';
const timeColor = '#4cc3ff';
const drawColor = '#ffb347';
const splitColors = ['#7bd88f', '#fc618d', '#fce566', '#948ae3', '#5ad4e6', '#fd9353'];

function drawAxes(context, box, label, top) {
    context.strokeStyle = axisColor;
    context.lineWidth = 1;
    context.strokeRect(box.x + 0.5, box.y + 0.5, box.w, box.h);
    context.fillStyle = axisColor;
    context.textBaseline = 'top';
    context.fillText(label, box.x + 4, box.y + 3);
    context.textAlign = 'right';
    context.fillText(top, box.x + box.w - 4, box.y + 3);
    context.textAlign = 'left';
}

function drawLine(context, box, values, max, color) {
    if (values.length === 1) {
        // One frame has no line yet: a dot where it would start.
        const y = box.y + box.h - (Math.min(values[0], max) / max) * box.h;
        context.fillStyle = color;
        context.fillRect(box.x + box.w - 4, y - 2, 4, 4);
        return;
    }
    context.strokeStyle = color;
    context.lineWidth = 1.5;
    context.beginPath();
    values.forEach((value, i) => {
        const x = box.x + (i * box.w) / (values.length - 1);
        const y = box.y + box.h - (Math.min(value, max) / max) * box.h;
        if (i === 0) context.moveTo(x, y);
        else context.lineTo(x, y);
    });
    context.stroke();
}

// Draws `frames` (the stats' FrameReportSummary list, oldest first) onto
// `canvas`. Returns the number of split boundaries drawn.
export function drawPlot(canvas, frames) {
    const context = canvas.getContext('2d');
    const {width, height} = canvas;
    context.clearRect(0, 0, width, height);
    context.font = '11px system-ui, sans-serif';
    const gap = 16;
    const half = (height - 3 * gap) / 2;
    const times = {x: 1, y: gap, w: width - 2, h: half};
    const splits = {x: 1, y: 2 * gap + half, w: width - 2, h: half};
    if (!frames.length) {
        drawAxes(context, times, 'frame time', '');
        drawAxes(context, splits, 'load equalizer splits', '');
        return 0;
    }
    const seconds = frames.map((f) => f.seconds ?? 0);
    const draws = frames.map((f) => f.stages?.draw ?? 0);
    const max = Math.max(...seconds, ...draws) || 1;
    drawAxes(context, times, 'frame time (blue), draw (orange)', `${(max * 1000).toFixed(1)} ms`);
    drawLine(context, times, seconds, max, timeColor);
    drawLine(context, times, draws, max, drawColor);

    const compounds = [...new Set(frames.flatMap((f) => Object.keys(f.splits ?? {})))].sort();
    drawAxes(context, splits,
             compounds.length ? 'load equalizer splits' : 'load equalizer splits: none', '1');
    let boundaries = 0;
    compounds.forEach((compound, c) => {
        const series = frames.map((f) => {
            const text = f.splits?.[compound];
            return text ? splitShares(text) : null;
        });
        const children = Math.max(...series.map((s) => s?.length ?? 0));
        for (let b = 1; b < children; ++b) {
            const values = series.map((s) => {
                if (!s) return 0;
                const total = s.reduce((a, x) => a + x, 0) || 1;
                return s.slice(0, b).reduce((a, x) => a + x, 0) / total;
            });
            drawLine(context, splits, values, 1, splitColors[(c + b - 1) % splitColors.length]);
            ++boundaries;
        }
    });
    context.fillStyle = axisColor;
    context.textBaseline = 'bottom';
    context.fillText(`frame ${frames[0].frame}`, 2, height);
    context.textAlign = 'right';
    context.fillText(`frame ${frames[frames.length - 1].frame}`, width - 2, height);
    context.textAlign = 'left';
    return boundaries;
}
