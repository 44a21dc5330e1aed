#!/usr/bin/python3
"""Draws the accuracy charts (PNG and SVG) from bench_accuracy's CSV files.
Usage: plot_accuracy.py CSVDIR IMAGEDIR"""
import csv, os, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

src, dst = sys.argv[1], sys.argv[2]
rows = lambda name: list(csv.DictReader(open(os.path.join(src, name))))
EST = ["cd", "cd4", "lr4d", "bspline"]
COL = {"cd": "tab:blue", "cd4": "tab:red", "lr4d": "tab:green", "bspline": "tab:purple"}


def save(fig, name):
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(dst, name + "." + ext), dpi=110)
    plt.close(fig)


# 1. gradients: accuracy against speed, and against noise
g = rows("gradients.csv")
fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
for e in EST:
    pts = [r for r in g if r["estimator"] == e and float(r["noise"]) == 0.0]
    ax[0].scatter([float(r["ns_per_voxel"]) for r in pts], [float(r["mean_deg"]) for r in pts], color=COL[e], label=e)
    for r in pts:
        ax[0].annotate("%s %s" % (r["scene"][:6], r["size"]), (float(r["ns_per_voxel"]), float(r["mean_deg"])),
                       fontsize=6, alpha=0.7)
ax[0].set_xlabel("ms per million voxels (= ns per voxel), 2 cores")
ax[0].set_ylabel("mean angular error, degrees (off-grid, trilinear)")
ax[0].set_yscale("log")
ax[0].set_title("accuracy against speed, no noise")
ax[0].legend()
for e in EST:
    pts = sorted([r for r in g if r["estimator"] == e and r["scene"] == "marschner-lobb" and r["size"] == "81"],
                 key=lambda r: float(r["noise"]))
    ax[1].plot([100 * float(r["noise"]) for r in pts], [float(r["mean_deg"]) for r in pts], "o-", color=COL[e], label=e)
ax[1].set_xlabel("Gaussian noise, % of the value range")
ax[1].set_ylabel("mean angular error, degrees")
ax[1].set_title("Marschner-Lobb 81^3 with noise")
ax[1].legend()
save(fig, "accuracy-gradients")

# 2. smoothing
s = rows("smoothing.csv")
fig, ax = plt.subplots(1, 2, figsize=(11, 4))
for i, scene in enumerate(["sphere (1% noise)", "cube crease"]):
    for f, style in (("gaussian", "o--"), ("bilateral", "s-")):
        pts = [r for r in s if r["scene"] == scene and r["filter"] == f]
        ax[i].plot([float(r["sigma_voxels"]) for r in pts], [float(r["mean_deg"]) for r in pts], style, label=f)
    ax[i].set_xlabel("level sigma, voxels")
    ax[i].set_ylabel("mean angular error, degrees")
    ax[i].set_title(scene + (": against the radial normal" if "sphere" in scene else ": against the face normal"))
    ax[i].legend()
save(fig, "accuracy-smoothing")

# 3. rendering
r = rows("rendering.csv")
fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
for scene, marker in (("sphere", "o"), ("marschner-lobb", "s")):
    for e in EST:
        pts = sorted([x for x in r if x["scene"] == scene and x["estimator"] == e and x["levels"] == "4"],
                     key=lambda x: float(x["step"]))
        ax[0].plot([float(x["frame_s"]) for x in pts], [float(x["rmse"]) for x in pts], marker + "-", color=COL[e],
                   label="%s %s" % (scene[:6], e), alpha=0.8)
ax[0].set_xscale("log")
ax[0].set_yscale("log")
ax[0].set_xlabel("frame time, s (256^2)")
ax[0].set_ylabel("RMSE against the reference (161^3, step 0.05)")
ax[0].set_title("image error against frame time (steps 2 .. 0.1)")
ax[0].legend(fontsize=7)
for scene, marker in (("sphere", "o"), ("marschner-lobb", "s")):
    pts = sorted([x for x in r if x["scene"] == scene and x["estimator"] == "cd4" and x["step"] == "0.5"],
                 key=lambda x: int(x["levels"]))
    ax[1].plot([int(x["levels"]) for x in pts], [float(x["rmse"]) for x in pts], marker + "-", label=scene)
ax[1].set_xlabel("normal levels (exaggerated shading)")
ax[1].set_ylabel("RMSE")
ax[1].set_title("levels, cd4, step 0.5")
ax[1].legend()
save(fig, "accuracy-rendering")
print("charts written to", dst)
