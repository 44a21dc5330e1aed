#!/usr/bin/python3
"""Charts the look benchmark (bench_look's CSV): for every exaggerated setting, its worst case over
the real volumes -- form against lit's (x) and detail against lit's (y), coloured by washout above
lit's, ringed where grain exceeds 0.4 of detail -- with the target region (form >= 0.9x, detail
>= 1.5x) and the default marked; toon shading for comparison. Prints the
settings that meet every target on every volume, best first by their worst detail ratio.
Also writes a Markdown summary: per volume, lit, toon, the default and the old default.
Usage: plot_look.py LOOK.csv OUT.png OUT-SUMMARY (scripts/look.sh: docs/look/SUMMARY.md)"""
import os
import csv
import sys
from collections import defaultdict

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
real = sorted({r["volume"] for r in rows if r["volume"] != "sphere"})
by = defaultdict(dict)  # (model, setting) -> volume -> row
for r in rows:
    by[(r["model"], r["setting"])][r["volume"]] = r
default = next(r["setting"] for r in rows if r["model"] == "exaggerated")

def worst(entry):
    vs = [entry[v] for v in real if v in entry]
    form = min(float(v["form_vs_lit"]) for v in vs)
    detail = min(float(v["detail_vs_lit"]) for v in vs)
    grain = max(float(v["grain_vs_detail"]) for v in vs)
    sphere = float(entry["sphere"]["form_vs_lit"]) if "sphere" in entry else float("nan")
    spread = min(float(v["spread_vs_lit"]) for v in vs)
    # washout above lit's of the same volume (the share of covered pixels at the white point)
    washout = max(float(v["washout"]) - float(by[("lit", "")][v["volume"]]["washout"]) for v in vs)
    return form, detail, grain, sphere, spread, washout

pts = []
for (model, setting), entry in by.items():
    if model == "lit":
        continue
    pts.append((model, setting) + worst(entry))

fig, ax = plt.subplots(figsize=(7.5, 5.5))
ex = [p for p in pts if p[0] == "exaggerated"]
sc = ax.scatter([p[2] for p in ex], [p[3] for p in ex], c=[p[7] for p in ex], cmap="viridis_r", s=14,
                vmin=0, vmax=0.5, label="exaggerated settings")
plt.colorbar(sc, label="washout above lit's (worst volume; target <= 0.1)")
bad = [p for p in ex if p[4] > 0.4]
ax.scatter([p[2] for p in bad], [p[3] for p in bad], facecolors="none", edgecolors="red", s=40, lw=0.7,
           label="grain / detail > 0.4")
for p in pts:
    if p[0] == "toon":
        ax.scatter(p[2], p[3], marker="s", color="tab:red", s=30)
        ax.annotate("toon " + p[1], (p[2], p[3]), fontsize=7, xytext=(3, 3), textcoords="offset points")
d = [p for p in ex if p[1] == default][0]
ax.scatter(d[2], d[3], marker="*", color="black", s=160, label="default")
ax.scatter(1, 1, marker="o", color="tab:blue", s=40, label="lit")
ax.axvline(0.9, color="grey", ls="--", lw=0.8)
ax.axhline(1.5, color="grey", ls="--", lw=0.8)
ax.set_xlabel("form / lit's form (worst real volume)")
ax.set_ylabel("detail / lit's detail (worst real volume)")
ax.set_title("Exaggerated shading settings on %d real volumes, 512x512" % len(real))
ax.legend(loc="lower right", fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)

WASHOUT = 0.1  # at most this much more of the covered image at the white point than lit's
ok = [p for p in ex if p[2] >= 0.9 and p[3] >= 1.5 and p[4] <= 0.4 and p[5] >= 0.9 and p[7] <= WASHOUT]
ok.sort(key=lambda p: -p[6])
out = []
out.append("Made by `scripts/look.sh` (bench_look, then plot_look.py) from [look.csv](look.csv).\n")
out.append("## Per volume: lit, toon, the default and the two earlier defaults (512x512, default camera and transfer function)\n")
out.append("| volume | model | form | detail | grain / detail | spread | washout | form / lit | detail / lit | spread / lit |")
out.append("|---|---|---|---|---|---|---|---|---|---|")
# the two earlier defaults: the first (a = a_b = 8, the mean of all terms) and the second (a_b = 4,
# which turned light-facing surfaces flat white: the washout statistic's reason)
old = [(k, "exaggerated (first default)") for k in by if k[0] == "exaggerated" and k[1].startswith("a=8 ab=8")]
old += [(k, "exaggerated (second default)") for k in by
        if k[0] == "exaggerated" and k[1] == "a=4 ab=4 kb=1 g=2 amb=0 sigma unit-light clamp" and k[1] != default]
for v in real + ["sphere"]:
    for key, name in [(("lit", ""), "lit"), (("toon", "a=4"), "toon a=4"), (("toon", "a=8"), "toon a=8"),
                      (("exaggerated", default), "exaggerated (default)")] + old:
        r = by[key].get(v)
        if not r:
            continue
        out.append("| %s | %s | %.3f | %.4f | %.2f | %.4f | %.3f | %.2f | %.2f | %.2f |" % (
            v, name, float(r["form"]), float(r["detail"]), float(r["grain_vs_detail"]), float(r["spread"]), float(r["washout"]),
            float(r["form_vs_lit"]), float(r["detail_vs_lit"]), float(r["spread_vs_lit"])))
out.append("\n## Settings that meet every target on every real volume, by worst-case spread\n")
out.append("Targets: form >= 0.9x lit, detail >= 1.5x lit, grain <= 0.4x its own detail and washout at most %.2f above lit's "
           "on each of the %d real volumes (%s), and form >= 0.9x lit on the sphere. %d of %d settings meet them. "
           "Worst case over the real volumes:\n" % (WASHOUT, len(real), ", ".join(real), len(ok), len(ex)))
out.append("| setting | form / lit | detail / lit | grain / detail | spread / lit | washout - lit's | sphere form / lit |")
out.append("|---|---|---|---|---|---|---|")
for p in ok:
    out.append("| %s%s | %.2f | %.2f | %.2f | %.2f | %+.3f | %.2f |" % (p[1], " (**default**)" if p[1] == default else "", p[2], p[3], p[4], p[6], p[7], p[5]))
for p in pts:
    if p[0] == "toon":
        out.append("| toon %s (for comparison) | %.2f | %.2f | %.2f | %.2f | %+.3f | %.2f |" % (p[1], p[2], p[3], p[4], p[6], p[7], p[5]))
out.append("\nThe default, worst case: form %.2f, detail %.2f, grain %.2f, spread %.2f, washout %+.3f of lit's, sphere form %.2f.\n"
           % (d[2], d[3], d[4], d[6], d[7], d[5]))
open(sys.argv[3], "w").write("\n".join(out) + "\n")
print("\n".join(out))
