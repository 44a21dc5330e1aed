#!/usr/bin/python3
"""Charts the look benchmark (bench_look's CSV). For every exaggerated setting, its worst case over
every view of the real volumes: the form correlation with lit's (x) against detail over lit's (y),
coloured by the worst black fraction, ringed where white exceeds lit's by more than 0.1; the target
region and the default marked, toon shading for comparison. Writes a Markdown summary: every
setting's worst case and its misses counted, the misses of the default and of the alternatives
docs/LOOK.md names, and per volume the default and the earlier default. The label volume (itk-labels) is held to the shading bounds only (black, white).
Usage: plot_look.py LOOK.csv OUT.png OUT-SUMMARY (scripts/look.sh: docs/look/SUMMARY.md)"""
import csv
import sys
from collections import defaultdict

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

BLACK, WHITE, FORM, FORM_SPHERE, DETAIL, GRAIN, SPREAD, RESOLUTION = 0.02, 0.10, 0.9, 0.95, 1.6, 0.4, 1.0, 0.15
LABELS = {"itk-labels"}  # label volumes: the shading bounds only
EARLIER = "a=10 ab=1 kb=1 g=3 amb=0 sigma raw-light clamp"

rows = list(csv.DictReader(open(sys.argv[1])))
views = sorted({(r["volume"], r["view"]) for r in rows}, key=lambda v: (v[0] == "sphere", v))
by = defaultdict(dict)  # (model, setting) -> (volume, view) -> row
for r in rows:
    by[(r["model"], r["setting"])][(r["volume"], r["view"])] = r
default = next(r["setting"] for r in rows if r["model"] == "exaggerated")
f = lambda r, k: float(r[k])


def failures(entry):
    """The targets a setting misses, by view, and its worst figures over the views."""
    miss = []
    worst = dict(black=0.0, dark=0.0, white=-1.0, form=1.0, detail=1e9, grain=0.0, spread=1e9)
    for (vol, view) in views:
        r = entry.get((vol, view))
        if r is None:
            continue
        label = vol in LABELS
        worst["black"] = max(worst["black"], f(r, "black"))
        worst["dark"] = max(worst["dark"], f(r, "dark"))
        worst["white"] = max(worst["white"], f(r, "white_vs_lit"))
        if f(r, "black") > BLACK: miss.append("%s %s black %.3f" % (vol, view, f(r, "black")))
        if f(r, "white_vs_lit") > WHITE: miss.append("%s %s white %+.3f" % (vol, view, f(r, "white_vs_lit")))
        if label:
            continue
        target = FORM_SPHERE if vol == "sphere" else FORM
        worst["form"] = min(worst["form"], f(r, "form_corr"))
        if f(r, "form_corr") < target: miss.append("%s %s form %.2f" % (vol, view, f(r, "form_corr")))
        if vol == "sphere":
            continue
        worst["detail"] = min(worst["detail"], f(r, "detail_vs_lit"))
        worst["grain"] = max(worst["grain"], f(r, "grain_vs_detail"))
        worst["spread"] = min(worst["spread"], f(r, "spread_vs_lit"))
        if f(r, "detail_vs_lit") < DETAIL: miss.append("%s %s detail %.2fx" % (vol, view, f(r, "detail_vs_lit")))
        # lit's own grain ratio where the data's grain already exceeds it (the CT seen from behind)
        grain = max(GRAIN, f(by[("lit", "")][(vol, view)], "grain_vs_detail"))
        if f(r, "grain_vs_detail") > grain + 1e-9: miss.append("%s %s grain %.2f" % (vol, view, f(r, "grain_vs_detail")))
        if f(r, "spread_vs_lit") < SPREAD: miss.append("%s %s spread %.2fx" % (vol, view, f(r, "spread_vs_lit")))
    # the 0.5 mm brain against the 1 mm brain, view by view: detail and form within 15%
    for (vol, view) in views:
        if vol != "ch2better" or ("ch2bet", view) not in entry or (vol, view) not in entry:
            continue
        a, b = entry[("ch2bet", view)], entry[(vol, view)]
        for k in ("detail", "form_corr"):
            if f(a, k) == 0 or abs(f(b, k) / f(a, k) - 1) > RESOLUTION:
                miss.append("ch2better %s %s %s of ch2bet's" % (view, k, "%.2fx" % (f(b, k) / f(a, k)) if f(a, k) else "n/a"))
    return miss, worst


pts = []
for (model, setting), entry in by.items():
    if model == "lit":
        continue
    miss, w = failures(entry)
    pts.append(dict(model=model, setting=setting, miss=miss, **w))
ex = [p for p in pts if p["model"] == "exaggerated"]
d = next(p for p in ex if p["setting"] == default)

fig, ax = plt.subplots(figsize=(7.5, 5.5))
sc = ax.scatter([p["form"] for p in ex], [p["detail"] for p in ex], c=[p["black"] for p in ex], cmap="magma_r", s=16,
                vmin=0, vmax=0.2, label="exaggerated settings")
plt.colorbar(sc, label="black fraction (worst view; target <= %.2f)" % BLACK)
bad = [p for p in ex if p["white"] > WHITE]
ax.scatter([p["form"] for p in bad], [p["detail"] for p in bad], facecolors="none", edgecolors="tab:blue", s=46, lw=0.8,
           label="white > lit's + %.1f" % WHITE)
for p in pts:
    if p["model"] == "toon":
        ax.scatter(p["form"], p["detail"], marker="s", color="tab:red", s=30)
        ax.annotate("toon " + p["setting"], (p["form"], p["detail"]), fontsize=7, xytext=(3, 3), textcoords="offset points")
e = [p for p in ex if p["setting"] == EARLIER]
if e:
    ax.scatter(e[0]["form"], e[0]["detail"], marker="x", color="black", s=60, label="earlier default")
ax.scatter(d["form"], d["detail"], marker="*", color="black", s=170, label="default")
ax.scatter(1, 1, marker="o", color="tab:green", s=40, label="lit")
ax.axvline(FORM, color="grey", ls="--", lw=0.8)
ax.axhline(DETAIL, color="grey", ls="--", lw=0.8)
nv = len([v for v in views if v[0] != "sphere"])
ax.set_xlabel("form: correlation of the 12 px-blurred shade with lit's (worst view)")
ax.set_ylabel("detail / lit's detail (worst view)")
ax.set_title("Exaggerated shading settings, %d views of real volumes, 512x512" % nv, fontsize=10)
ax.legend(loc="upper left", fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)

# The summary: every setting's worst case and how many targets it misses; the default's misses in
# full and the named alternatives' by target; the default and the earlier default per volume; the
# two samplings of the Colin27 brain view by view.
ALTERNATIVES = [  # the settings docs/LOOK.md compares the default with
    "a=6 ab=1 kb=1 g=2 amb=0 constant raw-light soft", "a=6 ab=1 kb=1 g=2.5 amb=0 constant raw-light soft",
    "a=6 ab=1 kb=1 g=2 amb=0 sigma raw-light soft", "a=6 ab=1 kb=1 g=2 amb=0 inv-sigma raw-light soft",
    "a=6 ab=1 kb=1 g=2 amb=0 constant unit-light soft", "a=10 ab=1 kb=1 g=1 amb=0 constant raw-light clamp",
    "a=10 ab=1 kb=1 g=3 amb=0 constant raw-light normalize", "a=10 ab=1 kb=1 g=1 amb=0 constant raw-light normalize",
    EARLIER]
ok = [p for p in ex if not p["miss"]]
# the names less what nearly every setting shares
short = lambda setting: " ".join(setting.replace(" amb=0 ", " ").replace(" ab=1", "").replace(" kb=1", "").replace(" raw-light", "").split())
out = ["Made by `scripts/look.sh` (bench_look, then plot_look.py) from [look.csv](look.csv).\n"]
out.append("Targets on every view: black (s < 0.05) <= %.2f, white (s > 0.95) <= lit's + %.2f; and but for the label "
           "volume: form correlation >= %.2f (sphere %.2f), detail >= %.1fx lit's, grain <= %.1f of its own detail (or lit's own ratio where that is higher), "
           "spread >= %.1fx lit's; ch2better's detail and form within %d%% of ch2bet's. %d views of %d volumes. "
           "%d of %d exaggerated settings meet every target on every view. Names as in look.csv, less "
           "what nearly all share: ab=1 kb=1 amb=0 raw-light.\n"
           % (BLACK, WHITE, FORM, FORM_SPHERE, DETAIL, GRAIN, SPREAD, RESOLUTION * 100, len(views), len({v[0] for v in views}),
              len(ok), len(ex)))
out.append("## Every setting's worst case over the views\n")
out.append("| setting | form | detail / lit | grain / detail | black | white - lit's | misses |")
out.append("|---|---|---|---|---|---|---|")
def line(p, name):
    return "| %s | %.2f | %.2f | %.2f | %.3f | %+.3f | %d |" % (
        name, p["form"], p["detail"], p["grain"], p["black"], p["white"], len(p["miss"]))
for p in sorted(pts, key=lambda p: (p["model"] != "exaggerated", len(p["miss"]), p["setting"])):
    name = ("toon " if p["model"] == "toon" else "") + short(p["setting"])
    name = "**%s** (default)" % name if p["setting"] == default else name + (" (earlier default)" if p["setting"] == EARLIER else "")
    out.append(line(p, name))
out.append("\n## What the default and the alternatives miss\n")
out.append("- **default**: " + ("; ".join(d["miss"]) if d["miss"] else "nothing"))
for name in ALTERNATIVES:
    p = next((p for p in ex if p["setting"] == name), None)
    if p is None:
        continue
    groups = defaultdict(list)  # target -> the misses' texts
    for m in p["miss"]:
        groups[m.split()[2] if not m.endswith("of ch2bet's") else "resolution"].append(m)
    out.append("- %s: %d; %s" % (short(name), len(p["miss"]), "; ".join(
        "%s on %d (%s)" % (k, len(v), v[0].replace(" %s " % k, " ", 1)) for k, v in sorted(groups.items())) or "nothing"))
def span(rs, k, fmt):
    lo, hi = min(f(r, k) for r in rs), max(f(r, k) for r in rs)
    return fmt % lo if fmt % lo == fmt % hi else (fmt + " to " + fmt) % (lo, hi)
out.append("\n## The default and the earlier default per volume (range over the views)\n")
out.append("| volume | setting | views | black (lit's) | white - lit's | form | detail / lit | grain / detail |")
out.append("|---|---|---|---|---|---|---|---|")
for vol in sorted({v[0] for v in views}, key=lambda v: [v0 for v0, _ in views].index(v)):
    vs = [v for v in views if v[0] == vol]
    for setting, name in [(default, "default"), (EARLIER, "earlier")]:
        rs = [by[("exaggerated", setting)][v] for v in vs if v in by[("exaggerated", setting)]]
        if not rs:
            continue
        lit = [by[("lit", "")][v] for v in vs]
        out.append("| %s | %s | %d | %s (%s) | %s | %s | %s | %s |" % (
            vol, name, len(rs), span(rs, "black", "%.3f"), span(lit, "black", "%.3f"), span(rs, "white_vs_lit", "%+.3f"),
            span(rs, "form_corr", "%.2f"), span(rs, "detail_vs_lit", "%.2f"), span(rs, "grain_vs_detail", "%.2f")))
pairs = [v[1] for v in views if v[0] == "ch2bet" and ("ch2better", v[1]) in by[("lit", "")]]
if pairs:
    out.append("\n## The brain at 1 mm (ch2bet) and 0.5 mm (ch2better), the default against lit\n")
    out.append("| view | detail 1 mm (lit) | detail 0.5 mm (lit) | form 1 mm | form 0.5 mm |")
    out.append("|---|---|---|---|---|")
    for view in pairs:
        a, b = by[("exaggerated", default)][("ch2bet", view)], by[("exaggerated", default)][("ch2better", view)]
        la, lb = by[("lit", "")][("ch2bet", view)], by[("lit", "")][("ch2better", view)]
        out.append("| %s | %.3f (%.3f) | %.3f (%.3f) | %.2f | %.2f |" % (
            view, f(a, "detail"), f(la, "detail"), f(b, "detail"), f(lb, "detail"), f(a, "form_corr"), f(b, "form_corr")))
out.append("\nThe default, worst case over the views: form %.2f, detail %.2fx lit, grain %.2f, spread %.2fx lit, black %.3f, "
           "dark %.3f, white %+.3f of lit's; %d targets missed.\n" % (d["form"], d["detail"], d["grain"], d["spread"], d["black"],
                                                              d["dark"], d["white"], len(d["miss"])))
open(sys.argv[3], "w").write("\n".join(out) + "\n")
print("\n".join(out[:8]))
print("default misses:", d["miss"])
