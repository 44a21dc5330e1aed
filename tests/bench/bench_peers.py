#!/usr/bin/python3
"""exshade-render against VTK's CPU ray caster on each one's own ground (issue 9): Colin27
(ch2bet), 512x512, step 0.5 mm, in one run, interleaved, medians.

Grounds:
  VTK's:     camera on +x 396 mm from (89.5, 108.5, 79.5) in VTK's image coordinates, up +z,
             44.8 deg; VTK's ramp: opacity 0 up to 40, rising to 0.6 at 120 and above; grey 0.55
             at 40 to white at 120 (exshade gets the same ramp as a transfer-function file).
  exshade's: exshade's default camera and its mri-brain preset (VTK gets the same camera, mapped
             through the NIfTI sform into its image coordinates, and the same ramp).
Modes: VTK shaded against exshade exaggerated (4 levels) and lit; VTK unshaded against exshade
none; each exshade model also with --termination 0.99222, where VTK's rays stop (exshade's
default, 0.998, marches further: up to 0.6% of a pixel more). vdb_render (OpenVDB's renderer, Debian's libopenvdb-tools) renders an opacity-matched grid
(build/tests/opacity_grid: sigma = -ln(1 - alpha) per mm of the same ramp, absorb + scatter = 1),
its own single scattering with a shadow ray per sample (-shadowstep 3): more work per sample. Threads: both on every core; VTK's count is the one its mapper reports back.
Clock: each renderer's own wall-clock timer around one frame. "frame": the median of 5 later
frames of one process, the acceleration structures built before them, for both (VTK: after its
first frame built the gradient and min-max structures; exshade: `--repeat 6`, after the scene
build and a first render). "with build": both inside (VTK: its first frame, which also opens the
window; exshade: scene build + its first render, which also faults in the image's memory).
Prints a markdown report. EXSHADE_BENCH_REPEATS sets the interleaved rounds (default 7)."""
import gzip, os, re, resource, shutil, struct, subprocess, sys, tempfile, time, json
sys.path.insert(0, os.path.dirname(__file__))
from common import *

REPEATS = int(os.environ.get("EXSHADE_BENCH_REPEATS", "7"))
RENDER = os.path.join(BIN, "exshade-render")
PREP = os.path.join(BIN, "exshade-prep")
VTK_PEER = os.path.join(os.path.dirname(__file__), "vtk_peer.py")


def sform(path):
    """The NIfTI-1 sform rows (3x4) and pixdim of a .nii.gz."""
    h = gzip.open(path).read(348)
    pixdim = struct.unpack("<8f", h[76:108])
    rows = [list(struct.unpack("<4f", h[280 + 16 * i:296 + 16 * i])) for i in range(3)]
    return rows, pixdim[1:4]


def solve3(m, b):
    """x with m x = b, 3x3, by Cramer's rule."""
    det = lambda a: (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                     + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
    d = det(m)
    out = []
    for c in range(3):
        mc = [[b[r] if k == c else m[r][k] for k in range(3)] for r in range(3)]
        out.append(det(mc) / d)
    return out


def world_to_vtk(rows, pix, p, direction=False):
    """exshade's world (the sform's RAS) to VTK's image coordinates (index times spacing; VTK's
    NIfTI reader puts the sform aside and keeps the origin at 0)."""
    m = [r[:3] for r in rows]
    b = [p[i] - (0.0 if direction else rows[i][3]) for i in range(3)]
    idx = solve3(m, b)
    return [idx[i] * pix[i] for i in range(3)]


def vtk_to_world(rows, pix, p, direction=False):
    idx = [p[i] / pix[i] for i in range(3)]
    return [sum(rows[r][k] * idx[k] for k in range(3)) + (0.0 if direction else rows[r][3]) for r in range(3)]


def fmt(v):
    return ",".join("%.6g" % x for x in v)


def exshade(stack, args, tf=None, out="peer.exr"):
    # 6 renders of the frame: "render" is the median of the last 5 (VTK's frame: the median of 5
    # later frames), "first" the first
    cmd = [RENDER, stack, "-o", os.path.join(WORK, out), "--res", "512,512", "--step", "0.5", "--verbose",
           "--repeat", "6"] + args
    if tf:
        cmd += ["--tf", tf]
    t = run(cmd)
    return {"render": number(r"(?m)^\s+render\s+([\d.]+) s", t), "first": number(r"(?m)^\s+first\s+([\d.]+) s", t),
            "build": number(r"build\s+([\d.]+) s", t),
            "samples": number(r"([\d.]+) M samples", t), "shaded": number(r"\(([\d.]+) M shaded\)", t)}


def vtk(args):
    t = run(["xvfb-run", "-a", "/usr/bin/python3", VTK_PEER, COLIN, "--res", "512,512", "--step", "0.5",
             "--frames", "5"] + args)
    return {"threads": int(number(r"threads=(\d+)", t)), "frame": number(r"frame_seconds=([\d.]+)", t),
            "first": number(r"first_seconds=([\d.]+)", t)}


OPACITY_GRID = os.path.join(ROOT, "build", "tests", "opacity_grid")
# VTK's fixed-point compositing stops a ray once its remaining opacity, in 15-bit fixed point
# (32767 = 1), falls below 0xff: at an opacity of 1 - 255/32767 = 0.99222 (exshade's default: 0.998)
VTK_TERMINATION = 1.0 - 255.0 / 32767.0
VTK_STOP_ARGS = ["--termination", "%.5f" % VTK_TERMINATION]
VTK_STOP = " --termination %.4f" % VTK_TERMINATION


def vdb_render(grid, cam):
    # vdb_render prints no thread count: its process's CPU time over its wall time says how many
    # cores it kept busy (the reading included, on one thread)
    r0, w0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.monotonic()
    t = run(["vdb_render", grid, os.path.join(WORK, "peer-vdb_render.png"), "-res", "512x512", "-step", "0.5", "-cpus", "0",
             "-absorb", "0.1,0.1,0.1", "-scatter", "0.9,0.9,0.9", "-v"] + cam)
    r1, w1 = resource.getrusage(resource.RUSAGE_CHILDREN), time.monotonic()
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return {"frame": float(re.findall(r"completed in ([\d.]+) sec", t)[-1]), "cores": cpu / (w1 - w0)}


def main():
    if shutil.which("xvfb-run") is None:
        sys.exit("bench_peers: xvfb-run is missing (scripts/setup.sh --bench installs the peers)")
    os.makedirs(WORK, exist_ok=True)
    stack = ensure(os.path.join(WORK, "ch2bet.vdb"), [PREP, COLIN, "-o", os.path.join(WORK, "ch2bet.vdb"), "--quiet"])
    rows, pix = sform(COLIN)
    meta = run(["vdb_print", "-m", stack])
    lo = number(r"exshade_threshold_lo: ([\d.eE+-]+)", meta)
    hi = number(r"exshade_visible_p99: ([\d.eE+-]+)", meta)
    ramp = os.path.join(WORK, "vtk-ramp.json")
    with open(ramp, "w") as f:
        json.dump({"space": "value", "points": [[40, 0.55, 0.55, 0.55, 0.0], [120, 1.0, 1.0, 1.0, 0.6]]}, f)

    # VTK's camera, in both frames
    v_look, v_eye, v_up = [89.5, 108.5, 79.5], [89.5 + 396.0, 108.5, 79.5], [0.0, 0.0, 1.0]
    e_look, e_eye, e_up = vtk_to_world(rows, pix, v_look), vtk_to_world(rows, pix, v_eye), vtk_to_world(rows, pix, v_up, True)
    vtk_cam_ex = ["--eye", fmt(e_eye), "--lookat", fmt(e_look), "--up", fmt(e_up), "--fov", "44.8"]
    vtk_cam_vtk = ["--eye=" + fmt(v_eye), "--lookat=" + fmt(v_look), "--up=" + fmt(v_up), "--fov=44.8"]
    # exshade's default camera, in both frames
    t = run([RENDER, stack, "-o", os.path.join(WORK, "peer.exr"), "--res", "64,64", "--verbose"])
    eye, look, up, fov = re.search(r"camera\s+eye (\S+) lookat (\S+) up (\S+) fov (\S+)", t).groups()
    vec = lambda s: [float(x) for x in s.split(",")]
    ex_cam_vtk = ["--eye=" + fmt(world_to_vtk(rows, pix, vec(eye))), "--lookat=" + fmt(world_to_vtk(rows, pix, vec(look))),
                  "--up=" + fmt(world_to_vtk(rows, pix, vec(up), True)), "--fov=" + fov]

    grounds = [
        ("VTK's camera and ramp", vtk_cam_ex, ramp, vtk_cam_vtk + ["--ramp", "vtk"]),
        ("exshade's camera and mri-brain ramp", [], None, ex_cam_vtk + ["--ramp", "exshade", "--lo=%g" % lo, "--hi=%g" % hi]),
    ]
    # vdb_render: the same cameras (exshade's world frame: the stack's transform), opacity-matched grids
    ex_default_cam = ["-translate", eye, "-lookat", look, "-up", up, "-fov", fov]
    vdb_cams = [["-translate", fmt(e_eye), "-lookat", fmt(e_look), "-up", fmt(e_up), "-fov", "44.8"], ex_default_cam]
    vdb_grids = []
    for g, tfarg in enumerate((ramp, "mri-brain")):
        out = os.path.join(WORK, "opacity-%d.vdb" % g)
        run([OPACITY_GRID, stack, tfarg, out])
        vdb_grids.append(out)
    runs = {}
    def add(key, r):
        runs.setdefault(key, []).append(r)
    for rep in range(REPEATS):
        for g, (name, excam, tf, vtkargs) in enumerate(grounds):
            add((g, "vtk", "on"), vtk(vtkargs + ["--shade", "on"]))
            # the last round's images stay for the termination diff below
            add((g, "ex", "exaggerated"), exshade(stack, excam + ["--shading", "exaggerated"], tf, "exact-%d.exr" % g))
            add((g, "ex", "lit"), exshade(stack, excam + ["--shading", "lit"], tf))
            # the same models stopping where VTK's rays stop (its early termination)
            add((g, "ex", "exaggerated" + VTK_STOP), exshade(stack, excam + ["--shading", "exaggerated"] + VTK_STOP_ARGS,
                                                            tf, "vtkstop-%d.exr" % g))
            add((g, "ex", "lit" + VTK_STOP), exshade(stack, excam + ["--shading", "lit"] + VTK_STOP_ARGS, tf))
            add((g, "vtk", "off"), vtk(vtkargs + ["--shade", "off"]))
            add((g, "ex", "none"), exshade(stack, excam + ["--shading", "none"], tf))
            add((g, "ex", "none" + VTK_STOP), exshade(stack, excam + ["--shading", "none"] + VTK_STOP_ARGS, tf))
            add((g, "vdb_render"), vdb_render(vdb_grids[g], vdb_cams[g]))
        # threads: exshade exaggerated on VTK's ground, 1 against all
        add(("t1",), exshade(stack, vtk_cam_ex + ["--threads", "1"], ramp))
        add(("t2",), exshade(stack, vtk_cam_ex + ["--threads", "0"], ramp))
        print("round %d of %d done" % (rep + 1, REPEATS), file=sys.stderr)

    med = lambda key, field: median([r[field] for r in runs[key]])
    print("# exshade-render against VTK, each on its own ground\n")
    print("Command: `/usr/bin/python3 tests/bench/bench_peers.py` (via `scripts/bench.sh`). Colin27 ch2bet, "
          "512x512, step 0.5 mm; %d interleaved rounds, medians. VTK 9 `vtkFixedPointVolumeRayCastMapper` under "
          "xvfb-run; each renderer timed by its own wall clock around one frame: \"frame\" is the median of 5 later "
          "frames of one process for both (exshade: `--repeat 6`), \"first frame\" / \"build + first frame\" the first, "
          "with the acceleration structures built inside it." % REPEATS)
    print("Machine: %s.\n" % machine())
    threads = sorted({r["threads"] for k, v in runs.items() if k[1:2] == ("vtk",) for r in v})
    print("VTK's mapper reported %s thread(s) (asked for %d); exshade ran on all %d cores (TBB).\n" %
          ("/".join(map(str, threads)), os.cpu_count(), os.cpu_count()))
    print("| ground | VTK mode | VTK frame s | VTK first frame s | exshade model | exshade frame s | exshade build + first frame s | "
          "exshade / VTK (frame) | target | M samples (shaded) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    targets = {"exaggerated": 0.5, "lit": 0.4, "none": 0.5}
    for m in ("exaggerated", "lit", "none"):
        targets[m + VTK_STOP] = targets[m]
    for g, (name, _, _, _) in enumerate(grounds):
        for vmode, models in (("on", ("exaggerated", "lit", "exaggerated" + VTK_STOP,
                                      "lit" + VTK_STOP)), ("off", ("none", "none" + VTK_STOP))):
            vf, v1 = med((g, "vtk", vmode), "frame"), med((g, "vtk", vmode), "first")
            for m in models:
                ef, eb = med((g, "ex", m), "render"), med((g, "ex", m), "build") + med((g, "ex", m), "first")
                ratio = ef / vf
                print("| %s | %s | %.4f | %.3f | %s | %.4f | %.4f | %.2f | <= %.1f: %s | %.2f (%.2f) |" % (
                    name, "shaded" if vmode == "on" else "unshaded", vf, v1, m, ef, eb, ratio, targets[m],
                    "met" if ratio <= targets[m] else "not met", med((g, "ex", m), "samples"), med((g, "ex", m), "shaded")))
    # vdb_render renders one frame a process: against exshade's first render, cold against cold
    print("\n| ground | vdb_render frame s (shadow rays) | exshade exaggerated first render s | exshade / vdb_render |")
    print("|---|---|---|---|")
    for g, (name, _, _, _) in enumerate(grounds):
        vf, ef = med((g, "vdb_render"), "frame"), med((g, "ex", "exaggerated"), "first")
        print("| %s | %.4f | %.4f | %.2f |" % (name, vf, ef, ef / vf))
    print("\nvdb_render (`-cpus 0`: all) prints no thread count; its processes used %s CPU-seconds a wall-second "
          "(median; the grid's reading, on one thread, included)." %
          " and ".join("%.2f" % med((g, "vdb_render"), "cores") for g in range(len(grounds))))
    # stopping where VTK stops: the last round's exaggerated image at exshade's default termination
    # against the one at VTK's (at most 1 - 0.99222 of a pixel is left out, premultiplied)
    print("\n| ground | exaggerated frame s, termination 0.998 | at %.4f | ratio | RMS difference | max difference |" %
          VTK_TERMINATION)
    print("|---|---|---|---|---|---|")
    for g, (name, _, _, _) in enumerate(grounds):
        d = subprocess.run(["oiiotool", os.path.join(WORK, "exact-%d.exr" % g), os.path.join(WORK, "vtkstop-%d.exr" % g),
                            "--diff"], capture_output=True, text=True).stdout
        ef, sf = med((g, "ex", "exaggerated"), "render"), med((g, "ex", "exaggerated" + VTK_STOP), "render")
        print("| %s | %.4f | %.4f | %.2f | %.5f | %.4f |" % (
            name, ef, sf, sf / ef, number(r"RMS error = ([\d.eE+-]+)", d), number(r"Max error\s*= ([\d.eE+-]+)", d)))
    t1, t2 = med(("t1",), "render"), med(("t2",), "render")
    print("\nexshade exaggerated on VTK's ground, 1 thread %.4f s, all %d threads %.4f s: %.2fx (target >= 1.8x)." %
          (t1, os.cpu_count(), t2, t1 / t2))


if __name__ == "__main__":
    main()
