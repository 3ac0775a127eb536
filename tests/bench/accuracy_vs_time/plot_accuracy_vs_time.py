#!/usr/bin/python3
"""Draws accuracy_vs_time.png from tessera-bench-accuracy's JSON: time per
frame against error, one point per codec setting, color and depth side by
side, for each link speed.

usage: plot_accuracy_vs_time.py <accuracy_vs_time.json> <out.png>
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")  # no display on build machines
import matplotlib.pyplot as plt  # noqa: E402

LINKS = ["1 GbE", "10 GbE"]


def label_points(ax, rows, xs, ys):
    """Names each point; neighbours in x alternate above and below, so
    settings that cost about the same stay readable."""
    order = sorted(range(len(rows)), key=lambda i: xs[i])
    for n, i in enumerate(order):
        dy = (6, -12, 16, -22)[n % 4]
        ax.annotate(rows[i]["codec"], (xs[i], ys[i]), textcoords="offset points",
                    xytext=(3, dy), fontsize=7, rotation=20,
                    arrowprops=dict(arrowstyle="-", linewidth=0.3, color="grey"))


def draw(ax, rows, link, error, exact, ylabel, title, log_y):
    xs = [r["frame_ms"][link] for r in rows]
    ys = [error(r) if error(r) is not None else exact for r in rows]
    lossy = [r["lossless"] is False for r in rows]
    ax.scatter([x for x, l in zip(xs, lossy) if not l], [y for y, l in zip(ys, lossy) if not l],
               marker="o", label="lossless")
    ax.scatter([x for x, l in zip(xs, lossy) if l], [y for y, l in zip(ys, lossy) if l],
               marker="^", label="lossy")
    label_points(ax, rows, xs, ys)
    ax.axhline(exact, color="grey", linewidth=0.5, linestyle=":")
    ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    ax.annotate("exact", (1.0, exact), xycoords=("axes fraction", "data"), xytext=(4, 0),
                textcoords="offset points", va="center", fontsize=8)
    ax.set_xlabel(f"time per frame at {link}: encode + transfer + decode (ms, log)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, which="both", linewidth=0.3)
    ax.margins(y=0.12)


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    with open(argv[1]) as f:
        data = json.load(f)
    rows = data["rows"]
    color = [r for r in rows if r["plane"] == "rgba8"]
    depth = [r for r in rows if r["plane"] == "depth32f"]
    size = f'{data["width"]}x{data["height"]}'

    # Exact color has no PSNR, exact depth no error to draw on a log axis:
    # each sits on a dotted line beyond every lossy point.
    finite = [r["psnr_db"] for r in color if r["psnr_db"] is not None]
    exact_psnr = max(finite) + 4 if finite else 60
    nonzero = [r["max_error"] for r in depth if r["max_error"] > 0]
    exact_depth = min(nonzero) / 10 if nonzero else 1e-9

    fig, axes = plt.subplots(2, 2, figsize=(15, 11))
    for row, link in enumerate(LINKS):
        draw(axes[row][0], color, link, lambda r: r["psnr_db"], exact_psnr,
             "PSNR over RGB (dB), higher is more accurate", f"color, rgba8 {size}, {link}", False)
        draw(axes[row][1], depth, link, lambda r: r["max_error"] or None, exact_depth,
             "max depth error (units of the depth range, log)", f"depth, float32 {size}, {link}",
             True)
    fig.suptitle("What accuracy costs in time (single-thread CPU time, best of "
                 f'{data["repeats"]} runs; transfer at the stated link speed)')
    fig.tight_layout()
    fig.savefig(argv[2], dpi=100)
    print(argv[2])


if __name__ == "__main__":
    main(sys.argv)
