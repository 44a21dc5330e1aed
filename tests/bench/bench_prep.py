#!/usr/bin/python3
"""exshade-prep benchmark: time and peak memory per estimator and filter on Colin27, its 0.5 mm
version and the sparse 512^3 scene; bytes per stored voxel in memory and on disk.
Prints a markdown report (the command and the machine included) on stdout."""
import os, re, sys
sys.path.insert(0, os.path.dirname(__file__))
from common import *

REPEATS = int(os.environ.get("EXSHADE_BENCH_REPEATS", "3"))


def mib(text):
    m = re.search(r"peak memory\s+([\d.]+) (\w+)", text)
    if not m:
        sys.exit("no peak memory in:\n" + text)
    return float(m.group(1)) * {"B": 1 / 1048576, "KiB": 1 / 1024, "MiB": 1, "GiB": 1024}[m.group(2)]


def prep(inp, extra, out):
    runs = []
    for _ in range(REPEATS):
        t = run([os.path.join(BIN, "exshade-prep"), inp, "-o", out, "--verbose"] + extra)
        runs.append(t)
    total = median([number(r"time total\s+([\d.]+) s", t) for t in runs])
    peak = median([mib(t) for t in runs])
    t = runs[0]
    return {
        "total": total, "peak": peak,
        "visible": number(r"visible\s+(\d+) voxels", t),
        "stored": number(r"stored\s+density (\d+) voxels", t),
        "mem": number(r"in memory .*?, ([\d.]+) bytes per stored", t),
        "disk": number(r"on disk\s+([\d.]+) bytes per stored", t),
        "smooth": median([number(r"time smooth \S+ x\d+\s+([\d.]+) s", r) for r in runs]),
    }


def main():
    os.makedirs(WORK, exist_ok=True)
    out = os.path.join(WORK, "prep.vdb")
    rows = []
    print("# exshade-prep benchmark\n")
    print("Command: `tests/bench/bench_prep.py` (via `scripts/bench.sh`), %d runs per row, medians." % REPEATS)
    print("Machine: %s.\n" % machine())
    print("| volume | estimator | filter | levels | visible voxels | stored voxels | total s | smooth s | ns per stored voxel | peak MiB | B/voxel in memory | B/voxel on disk |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    cases = [("Colin27 ch2bet (1 mm)", COLIN, e, f) for e in ("cd", "cd4", "lr4d", "bspline") for f in ("gaussian", "bilateral")]
    cases += [("Colin27 ch2better (0.5 mm)", COLIN_HALF_MM, "bspline", f) for f in ("gaussian", "bilateral")]
    cases += [("sparse 512^3", sparse_scene(), "bspline", f) for f in ("gaussian", "bilateral")]
    # the cascade's sparse taps (--sparse-taps) beside the default dense ones, for the default filter
    cases += [(n, i, "bspline", "bilateral --sparse-taps") for n, i in
              (("Colin27 ch2bet (1 mm)", COLIN), ("Colin27 ch2better (0.5 mm)", COLIN_HALF_MM))]
    results = {}
    for name, inp, est, filt in cases:
        words = filt.split()
        r = prep(inp, ["--estimator", est, "--filter", words[0], "--levels", "4"] + words[1:], out)
        results[(name, est, filt)] = r
        print("| %s | %s | %s | 4 | %d | %d | %.2f | %.2f | %.0f | %.0f | %.1f | %.1f |" % (
            name, est, filt, r["visible"], r["stored"], r["total"], r["smooth"], 1e9 * r["total"] / r["stored"],
            r["peak"], r["mem"], r["disk"]))
        sys.stdout.flush()
    print("\n## Half precision on disk (`--half`)\n")
    print("| volume | B/voxel on disk, float | B/voxel on disk, half |")
    print("|---|---|---|")
    for name, inp in (("Colin27 ch2bet (1 mm)", COLIN), ("sparse 512^3", sparse_scene())):
        h = prep(inp, ["--half"], out)
        f = results[(name, "bspline", "bilateral")]
        print("| %s | %.1f | %.1f |" % (name, f["disk"], h["disk"]))
    c = results[("Colin27 ch2bet (1 mm)", "bspline", "bilateral")]
    b = results[("Colin27 ch2better (0.5 mm)", "bspline", "bilateral")]
    s = results[("sparse 512^3", "bspline", "bilateral")]
    print("\n## Against the targets (the defaults: bspline, bilateral, 4 levels)\n")
    print("- Colin27 1 mm: %.2f s (target <= 5 s)." % c["total"])
    print("- Colin27 0.5 mm: %.2f s = %.1fx the 1 mm time for %.1fx the stored voxels (target <= 9x)." % (
        b["total"], b["total"] / c["total"], b["stored"] / c["stored"]))
    print("- Sparse 512^3: %.0f ns per stored voxel against Colin27's %.0f: %.2fx (target <= 1.5x)." % (
        1e9 * s["total"] / s["stored"], 1e9 * c["total"] / c["stored"], (s["total"] / s["stored"]) / (c["total"] / c["stored"])))


if __name__ == "__main__":
    main()
