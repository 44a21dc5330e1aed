#!/usr/bin/python3
"""Chart of docs/accuracy/compact.csv (bench_compact): bytes a normal voxel against the worst
frame's image error, one line per volume over the compact-stack choices.
    /usr/bin/python3 tests/bench/plot_compact.py docs/accuracy/compact.csv docs/images/accuracy-compact.png"""
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
worst = {}
for r in rows:
    k = (r["volume"], r["choice"])
    b, e = float(r["bytes_per_normal_voxel"]), float(r["rms"])
    worst[k] = (b, max(e, worst.get(k, (b, 0.0))[1]))
fig, ax = plt.subplots(figsize=(7, 4.2))
for vol in dict.fromkeys(r["volume"] for r in rows):
    pts = [(worst[(v, c)][0], max(worst[(v, c)][1], 1e-6), c) for (v, c) in worst if v == vol and c != "full"]
    pts.sort()
    ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=vol)
    labels = {}
    for b, e, c in pts:  # choices that made the same stack share one label
        labels.setdefault((b, e), []).append(c)
    for (b, e), cs in labels.items():
        ax.annotate(" = ".join(cs), (b, e), textcoords="offset points", xytext=(4, 4), fontsize=7)
ax.axhline(0.005, color="grey", linestyle="--", linewidth=0.8)
ax.text(9.5, 0.0055, "RMS 0.005", fontsize=7, color="grey")
ax.set_yscale("log")
ax.set_xlabel("bytes on disk per normal voxel")
ax.set_ylabel("worst frame's RMS against full resolution")
ax.set_title("Compact stacks: bytes against image error (512x512, exaggerated and lit, 3 views)", fontsize=9)
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
