#!/usr/bin/python3
"""exshade-render benchmark: frame time per shading model at 512x512, step 0.5 voxel, on the 64^3
sphere, the UNC head and Colin27; load time apart; samples per second per core; skipping on
against off; 1 against 2 threads. The peers are measured by bench_peers.py. Prints a markdown
report on stdout."""
import os, re, shutil, sys
sys.path.insert(0, os.path.dirname(__file__))
from common import *

REPEATS = int(os.environ.get("EXSHADE_BENCH_REPEATS", "9"))
RENDER = os.path.join(BIN, "exshade-render")
PREP = os.path.join(BIN, "exshade-prep")
CORES = os.cpu_count()


def stack(name, inp, extra):
    out = os.path.join(WORK, name + ".stack.vdb")
    if not os.path.exists(out):
        run([PREP, inp, "-o", out, "--quiet"] + extra)
    return out


def parse(t):
    r = {
        "render": number(r"render\s+([\d.]+) s", t),
        "load": number(r"load\s+([\d.]+) s", t),
        "build": number(r"build\s+([\d.]+) s", t),
        "samples": number(r"([\d.]+) M samples", t) * 1e6,
    }
    r["camera"] = re.search(r"camera\s+eye (\S+) lookat (\S+) up (\S+) fov (\S+)", t).groups()
    return r


def frames(st, argsets):
    """Runs every argument set REPEATS times, interleaved (a, b, c, a, b, c, ...), so drift on a
    shared machine hits all alike; returns the medians of each."""
    runs = [[] for _ in argsets]
    for _ in range(REPEATS):
        for i, args in enumerate(argsets):
            runs[i].append(parse(run([RENDER, st, "-o", os.path.join(WORK, "bench.exr"), "--res", "512,512",
                                      "--step", "0.5", "--verbose"] + args)))
    out = []
    for rs in runs:
        r = dict(rs[0])
        for key in ("render", "load", "build"):
            r[key] = median([x[key] for x in rs])
        out.append(r)
    return out


def frame(st, args):
    return frames(st, [args])[0]


def main():
    os.makedirs(WORK, exist_ok=True)
    vols = [
        ("sphere 64^3", sphere_scene(), [], None),
        ("UNC head 128x128x84", UNC, UNC_ARGS, UNC),
        ("Colin27 ch2bet 181x217x181", COLIN, [], COLIN),
    ]
    print("# exshade-render benchmark\n")
    print("Command: `tests/bench/bench_render.py` (via `scripts/bench.sh`); 512x512, step 0.5 voxel, "
          "4 normal levels (bilateral, bspline: the defaults), default camera and transfer function; %d runs per figure, "
          "medians, the runs compared in one table interleaved." % REPEATS)
    print("Machine: %s.\n" % machine())
    print("## Frame time per shading model\n")
    print("| volume | load s | build s | none s | lit s | exaggerated s | exaggerated / lit | M samples/s per core (exaggerated) |")
    print("|---|---|---|---|---|---|---|---|")
    results = {}
    for name, inp, extra, _ in vols:
        st = stack(name.split()[0].lower(), inp, extra)
        models = ("none", "lit", "exaggerated")
        r = dict(zip(models, frames(st, [["--shading", m] for m in models])))
        results[name] = (st, r)
        e = r["exaggerated"]
        print("| %s | %.3f | %.3f | %.4f | %.4f | %.4f | %.2f | %.1f |" % (
            name, e["load"], e["build"], r["none"]["render"], r["lit"]["render"], e["render"],
            e["render"] / r["lit"]["render"], e["samples"] / e["render"] / CORES / 1e6))
        sys.stdout.flush()

    print("\n## Empty-space skipping on against off (exaggerated)\n")
    print("| volume | skip s | --no-skip s | speed-up | samples with skip | samples without |")
    print("|---|---|---|---|---|---|")
    sparse = stack("sparse512", sparse_scene(), [])
    for name, st in (("sparse 512^3 (>99% empty)", sparse), ("Colin27 ch2bet", results[vols[2][0]][0])):
        on, off = frames(st, [[], ["--no-skip"]])
        print("| %s | %.4f | %.4f | %.1fx | %.2f M | %.2f M |" % (name, on["render"], off["render"], off["render"] / on["render"],
                                                               on["samples"] / 1e6, off["samples"] / 1e6))
    print("\n## Threads (Colin27, exaggerated)\n")
    st = results[vols[2][0]][0]
    one, two = frames(st, [["--threads", "1"], ["--threads", "2"]])
    print("| 1 thread s | 2 threads s | speed-up |\n|---|---|---|\n| %.4f | %.4f | %.2fx |" % (one["render"], two["render"], one["render"] / two["render"]))
    print("\nThe peers (VTK, vdb_render), each on its own ground: `tests/bench/bench_peers.py`, docs/bench/peers.md.")

if __name__ == "__main__":
    main()
