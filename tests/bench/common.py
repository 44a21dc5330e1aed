"""Shared helpers for exshade's benchmarks: run a tool, parse its --verbose figures, medians."""
import os, re, statistics, subprocess, sys, platform, datetime

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BIN = os.path.join(ROOT, "build", "bin")
SCENES = os.path.join(ROOT, "build", "grids", "exshade-scenes")
WORK = os.path.join(ROOT, "out", "bench")
COLIN = "/usr/share/mricron/templates/ch2bet.nii.gz"
COLIN_HALF_MM = "/usr/share/mricron/templates/ch2better.nii.gz"
UNC = "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den"
UNC_ARGS = ["--dims", "128,128,84", "--offset", "62", "--spacing", "2,2,2"]


def run(cmd, env=None):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    if p.returncode != 0:
        sys.exit("benchmark command failed (%d): %s\n%s" % (p.returncode, " ".join(cmd), p.stdout))
    return p.stdout


def number(pattern, text, group=1):
    m = re.search(pattern, text)
    if not m:
        sys.exit("pattern %r not found in:\n%s" % (pattern, text))
    return float(m.group(group))


def median(xs):
    return statistics.median(xs)


def machine():
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return "%s, %d cores, %s, %s" % (cpu, os.cpu_count(), platform.platform(), datetime.date.today().isoformat())


def ensure(path, cmd):
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        run(cmd)
    return path


def sparse_scene():
    return ensure(os.path.join(WORK, "sparse512.vdb"),
                  [SCENES, "sparse-blobs", "-o", os.path.join(WORK, "sparse512.vdb"), "--size", "512,512,512"])


def sphere_scene():
    return ensure(os.path.join(WORK, "sphere64.nii"),
                  [SCENES, "sphere", "-o", os.path.join(WORK, "sphere64.nii"), "--size", "64,64,64", "--format", "nii"])
