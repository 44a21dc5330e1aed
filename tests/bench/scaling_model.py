#!/usr/bin/env python3
"""The model of a distributed exshade-prep and exshade-render at 16 to 1024 ranks
(docs/SCALING.md), fed by figures measured on this machine (each with the command that measured
it), and a chart of it.

    /usr/bin/python3 tests/bench/scaling_model.py [CHART.png]

Assumptions (documented in docs/SCALING.md): one rank a node of CORES cores; k-d parts near cubes
of side s = (box / R)^(1/3); a part computes its box grown by the margin m on each side, so its
work and memory grow by ((s + 2m) / s)^3; rank 0 reads the input alone and sends each rank its
region (4 bytes a voxel, uncompressed: an upper bound) one after the other over a link of
BANDWIDTH; the gather and the manifest cost latency only.
Render: a rank's memory is a fixed part plus its share of the data (fitted to the 1, 2 and 4 rank
measurements); its frame is its share of the one-process render's samples on CORES cores, the
ray set-up of its part's rectangle, and direct send: a k-d part near a cube covers R^(-2/3) of
the image, so a rank sends W H 16 R^(-2/3) bytes (RGBA floats) to the R^(2/3) bands it meets,
and rank 0 gathers the W H 16 bytes of the image; an all-to-all of message sizes costs R
latencies.
"""
import sys

CORES = 32             # cores a node
BANDWIDTH = 10e9       # bytes/s, rank 0's link
LATENCY = 2e-6         # s a message

# measured here (2 cores): tests/bench/prep_ranks.sh ch2better.nii.gz 3 (one process), the
# normal set N and its bounding box from exshade-inspect, the reach from build/tests/bench_bricks
# (29 at 0.5 mm; the 0.25 mm reach is twice that: the same world sigmas in voxels of half the size)
HERE_CORES = 2
WHOLE_SECONDS_PER_N = 21.07 / 14.0e6      # ch2better: 21.07 s for 14.0 M normal voxels
BYTES_PER_N = 924 * 2**20 / 14.0e6        # its peak, 924 MiB, over the same
CASES = {
    # name: (normal voxels, their bounding box in voxels, margin = reach + halo + dilations, import s:
    # rank 0's "import, classify and partition", exshade-prep ch2better.nii.gz --parts 4 --verbose,
    # median of 3; at 0.25 mm taken as 8x that, for 8x the voxels)
    "ch2better 0.5 mm": (14.0e6, 291 * 363 * 310, 29 + 4, 0.48),
    "Colin27 0.25 mm": (109.5e6, 581 * 725 * 619, 58 + 4, 8 * 0.48),
}
RANKS = [16, 64, 256, 1024]

# render, measured here: tests/bench/render_ranks.sh ch2better.nii.gz 3 1 2 4 (4 k-d parts; the
# largest rank's peak 983, 697, 551 MiB at 1, 2, 4 ranks: fixed 408 MiB + 575 MiB / R, least
# squares), the one-process frame of the whole stack 0.0393 s (512 x 512 default), a part's ray
# set-up over the whole image 0.0054 s (an upper bound: (0.0554 - 0.0393) s for the 3 further
# parts at 1 rank, their compositing included); the 0.25 mm
# Colin27 in 32 parts over 4 ranks: 1746 MiB a rank (mpirun -n 4 exshade-render ... --verbose,
# median of 3), so 4 (1746 - 408) MiB of data; its one-process frame taken as ch2better's times
# its samples (1.87 M against 0.87 M, the renders' --verbose)
RENDER_FIXED = 408 * 2**20
RENDER_CASES = {
    # name: (data bytes, one-process frame s on HERE_CORES)
    "ch2better 0.5 mm": (575 * 2**20, 0.0393),
    "Colin27 0.25 mm": (4 * (1746 - 408) * 2**20, 0.0393 * 1.87 / 0.87),
}
SETUP_SECONDS = 0.0054   # a part's ray set-up over all of a 512 x 512 image, on HERE_CORES
IMAGE = 512 * 512        # pixels
RGBA_BYTES = 16


def render_model(data, frame, r):
    memory = RENDER_FIXED + data / r
    share = r ** (-2.0 / 3.0)  # of the image a part covers
    render = (frame / r + SETUP_SECONDS * share) * HERE_CORES / CORES
    sent = IMAGE * RGBA_BYTES * share
    composite = sent / BANDWIDTH + r ** (2.0 / 3.0) * LATENCY + r * LATENCY
    gather = IMAGE * RGBA_BYTES / BANDWIDTH + r * LATENCY
    return memory, render + composite + gather, sent


def model(n, box, m, t_import, r):
    s = (box / r) ** (1.0 / 3.0)
    grow = ((s + 2 * m) / s) ** 3
    memory = BYTES_PER_N * n / r * grow + 4 * box / r * grow
    compute = WHOLE_SECONDS_PER_N * HERE_CORES / CORES * n / r * grow
    send = (r - 1) * 4 * box / r * grow / BANDWIDTH + r * LATENCY
    return s, grow, memory, t_import + send + compute + r * LATENCY


def main():
    print(f"model: {CORES} cores a node, {BANDWIDTH / 1e9:g} GB/s, {LATENCY * 1e6:g} us a message")
    print("| case | ranks | part side | work x | memory of a rank | prep time |")
    print("|---|---|---|---|---|---|")
    rows = {}
    for name, (n, box, m, t_import) in CASES.items():
        for r in RANKS:
            s, grow, memory, time = model(n, box, m, t_import, r)
            rows.setdefault(name, []).append((r, memory, time))
            print(f"| {name} | {r} | {s:.0f} | {grow:.1f} | {memory / 2**20:.0f} MiB | {time:.1f} s |")
    print()
    print("| case | ranks | memory of a rank | frame (512 x 512) | sent by a rank |")
    print("|---|---|---|---|---|")
    frames = {}
    for name, (data, frame) in RENDER_CASES.items():
        for r in RANKS:
            memory, t, sent = render_model(data, frame, r)
            frames.setdefault(name, []).append((r, memory, t))
            print(f"| {name} | {r} | {memory / 2**20:.0f} MiB | {t * 1e3:.1f} ms | {sent / 2**20:.3f} MiB |")
    if len(sys.argv) > 1:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 3, figsize=(12, 3.4))
        for name, pts in rows.items():
            ax[0].loglog([p[0] for p in pts], [p[1] / 2**20 for p in pts], "o-", label="prep, " + name)
            ax[1].loglog([p[0] for p in pts], [p[2] for p in pts], "o-", label=name)
        for name, pts in frames.items():
            ax[0].loglog([p[0] for p in pts], [p[1] / 2**20 for p in pts], "s--", label="render, " + name)
            ax[2].loglog([p[0] for p in pts], [p[2] * 1e3 for p in pts], "s--", label=name)
        ax[0].set(xlabel="ranks", ylabel="memory of a rank (MiB)")
        ax[1].set(xlabel="ranks", ylabel="prep time (s)")
        ax[2].set(xlabel="ranks", ylabel="render frame, 512 x 512 (ms)")
        ax[0].legend(fontsize=7)
        ax[2].legend(fontsize=7)
        for a in ax:
            a.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        fig.savefig(sys.argv[1], dpi=110)


if __name__ == "__main__":
    main()
