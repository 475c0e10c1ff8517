#!/usr/bin/python3
"""Plots of an `slf bench` report: PSNR against time per frame and against file size.

Usage: plot_bench.py REPORT.json [OUT_DIR]   (OUT_DIR defaults to the report's folder)
Writes psnr_vs_time.png and psnr_vs_size.png. Needs python3-matplotlib (scripts/install-deps.sh).
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MARKERS = {"slf": "o", "raw": "s", "zstd": "D", "jpeg": "^"}


def series(rows):
    """Groups rows into labelled series: the alpha sweep of each level, then single points."""
    groups = {}
    for r in rows:
        if r["factor"] == "noise check":  # a copy of the default row, for the noise check only
            continue
        if r["factor"] in ("alpha", "default", "directional level") and r["kind"] == "slf" \
                and r["vq"] and r["group_size"] == 8 and r["filter"] == "nearest" \
                and r["projection"] == "parallel":
            key = "slf level %d, alpha sweep" % r["directional_level"]
        else:
            key = r["name"]
        groups.setdefault(key, []).append(r)
    for key, rs in groups.items():
        rs.sort(key=lambda r: r["alpha"])
        yield key, rs


def plot(rows, x_of, xlabel, path, logx):
    fig, ax = plt.subplots(figsize=(8, 5.5), dpi=110)
    for label, rs in series(rows):
        marker = MARKERS.get(rs[0]["kind"], "o")
        xs = [x_of(r) for r in rs]
        ys = [r["psnr_db"] for r in rs]
        ax.plot(xs, ys, marker=marker, linestyle="-" if len(rs) > 1 else "none", label=label)
        if len(rs) > 1:
            for r, x, y in zip(rs, xs, ys):
                ax.annotate("%g%%" % (100 * r["alpha"]), (x, y), textcoords="offset points",
                            xytext=(4, -10), fontsize=7)
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("PSNR against ground truth, dB (mean of the views)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    with open(sys.argv[1]) as f:
        report = json.load(f)
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.dirname(os.path.abspath(sys.argv[1]))
    rows = report["rows"]
    st = report["settings"]
    where = "%s level %d, %d views at %dpx" % (st["positional_base"], st["positional_level"],
                                               st["views"], st["image_side"])
    plot(rows, lambda r: r["lookup_ms"] + r["draw_ms"],
         "lookup + drawing time per frame, ms (%s, %d thread(s))" % (where, st["threads"]),
         os.path.join(out, "psnr_vs_time.png"), logx=True)
    plot(rows, lambda r: r["bytes"] / 1024.0, "file size, KiB (%s)" % where,
         os.path.join(out, "psnr_vs_size.png"), logx=True)


if __name__ == "__main__":
    main()
