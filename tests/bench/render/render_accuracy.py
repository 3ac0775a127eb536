#!/usr/bin/python3
"""Measures the pictures of tessera-bench-render-accuracy against each
knob's reference and writes the table (Markdown) and the plot (time per
frame against error, one panel per knob).

Errors come from the field's libraries: PSNR and SSIM from scikit-image,
FLIP (NVIDIA's perceptual difference, 0 = the same picture) from the
flip-evaluator package. A picture of another size than the table's is
brought to it first: a smaller one (a resolution scale) enlarged
bilinearly, as a viewer stretching it would; a larger one (a supersampled
reference) averaged down by whole pixels.

usage: render_accuracy.py <render_accuracy.json> <out.md> <out.png>
"""
import json
import os
import sys

import matplotlib
import numpy as np
from skimage import io, metrics, transform

matplotlib.use("Agg")  # no display on build machines
import matplotlib.pyplot as plt  # noqa: E402

try:
    import flip_evaluator
except ImportError:  # the table says so; PSNR and SSIM are still measured
    flip_evaluator = None


def load(folder, name, width, height):
    """RGB in [0, 1] at the table's size."""
    image = io.imread(os.path.join(folder, name))[..., :3].astype(np.float64) / 255
    h, w = image.shape[:2]
    if (w, h) == (width, height):
        return image
    if w > width:
        if w % width or h % height or w // width != h // height:
            sys.exit(f"{name}: {w}x{h} is no whole multiple of {width}x{height}")
        f = w // width
        return transform.downscale_local_mean(image, (f, f, 1))
    return transform.resize(image, (height, width, 3), order=1, anti_aliasing=False)


def errors(reference, image):
    psnr = metrics.peak_signal_noise_ratio(reference, image, data_range=1)
    ssim = metrics.structural_similarity(reference, image, channel_axis=2, data_range=1)
    flip = None
    if flip_evaluator is not None:
        _, flip, _ = flip_evaluator.evaluate(reference.astype(np.float32),
                                             image.astype(np.float32), "LDR")
    return psnr, ssim, flip


def main(data_file, md_file, png_file):
    with open(data_file) as f:
        data = json.load(f)
    folder = os.path.dirname(data_file)
    width, height = data["size"]
    lines = [
        f"Rendered at {width}x{height} on `{data['backend']}`, one window "
        "(`configs/1-window.eqc`); time per frame is the median of "
        f"{data['repeats']} frames (clear, draw, color readback) after a warm-up. "
        "Each knob's error is against its reference, rendered at a finer setting than the "
        "knob's range. PSNR and SSIM: scikit-image; FLIP: flip-evaluator (mean, "
        "0 = the same picture)."
        + ("" if flip_evaluator else " flip-evaluator is not installed here: no FLIP column."),
        "",
        "| scene | knob | setting | frame (ms) | PSNR (dB) | SSIM | FLIP |",
        "|---|---|---|--:|--:|--:|--:|",
    ]
    panels = []
    for knob in data["knobs"]:
        ref = knob["reference"]
        reference = load(folder, ref["image"], width, height)
        points = []
        for s in knob["settings"]:
            psnr, ssim, flip = errors(reference, load(folder, s["image"], width, height))
            shown_psnr = "exact" if np.isinf(psnr) else f"{psnr:.2f}"
            shown_flip = "-" if flip is None else f"{flip:.4f}"
            label = s["label"]
            samples = s["drawn"]["samples"]
            if label.startswith("MSAA") and samples != s["value"]:
                label += f" (the GL drew {samples})"
            lines.append(f"| {knob['scene']} | {knob['knob']} | {label} | "
                         f"{s['ms_median']:.1f} | {shown_psnr} | {ssim:.4f} | {shown_flip} |")
            points.append((s["label"], s["ms_median"], flip if flip is not None else 1 - ssim))
        lines.append(f"| {knob['scene']} | {knob['knob']} | reference: {ref['label']} | "
                     f"{ref['ms_median']:.1f} | | | |")
        panels.append((f"{knob['knob']} ({knob['scene']})", points))
    with open(md_file, "w") as f:
        f.write("\n".join(lines) + "\n")

    columns = 3
    rows = max(1, (len(panels) + columns - 1) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(5 * columns, 3.6 * rows), squeeze=False)
    for ax in axes.flat[len(panels):]:
        ax.axis("off")
    for ax, (title, points) in zip(axes.flat, panels):
        ax.plot([p[1] for p in points], [p[2] for p in points], marker="o")
        for label, ms, err in points:
            ax.annotate(label, (ms, err), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("time per frame (ms)")
        ax.set_ylabel("FLIP" if flip_evaluator else "1 - SSIM")
        ax.grid(True, linewidth=0.3)
    fig.tight_layout()
    fig.savefig(png_file, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
