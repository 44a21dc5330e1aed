// bench_nanovdb: issue 9's NanoVDB trial. Exaggerated shading of 4 levels, one frame, every
// sample fetched three ways inside one marcher (the same lattice, the same walk over the
// occupancy tree, the same transfer table, shading math and compositing), so only the fetch of a
// sample's density and its four blended gradients differs:
//   exshade      the density bricks and the normal pack (exshade-render's fetch);
//   nano-grids   NanoVDB grids converted from the stack: the density as a NanoGrid<float>, each
//                level as a NanoGrid<Vec3f>, each read by NanoVDB's trilinear sampler with its
//                cached stencil (five tree walks per new cell);
//   nano-index   one NanoGrid<int32_t> numbering every voxel of the density's leaves, with
//                side-car arrays of density and the four levels by that number (one tree walk
//                per new cell: the design issue 9 names; NanoVDB 32.4, the Debian version, has
//                no IndexGrid type, so the index is an int32 grid and the channels are arrays).
// The harness shades one sample at a time for all three (ShadeExaggerated's operator(), where
// exshade-render shades 4 samples of a ray at once), so only the fetches differ. exshade-render's
// own frame is timed beside them. The memory column counts the channels each fetch reads: for
// exshade the normal records and the bricks' density and record indices, for NanoVDB the grids'
// buffers, or the index grid and its side-car arrays. Frames are
// interleaved, 2 threads (all of this machine's), median of the rounds; the NanoVDB grids are
// built before the frames (their build time is printed). Each image is compared with exshade's.
// Usage: bench_nanovdb STACK.vdb TF CAMERA [ROUNDS]
//   TF: a preset name or a transfer-function file; CAMERA: vtk (VTK's ground of bench_peers.py,
//   for the Colin27 ch2bet stack, world mm) or default (exshade-render's default camera).
#include "common/progress.h"
#include "tests/bench/vtk_ground.h"
#include "render/integrate/march_models.h"
#include "render/shade/exaggerated.h"
#include "render/renderer.h"
#include "stack/stack_file.h"
#include <nanovdb/util/OpenToNanoVDB.h>
#include <nanovdb/util/SampleFromVoxels.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

using namespace exshade;
using namespace exshade::render;
using namespace exshade::render::detail;
using openvdb::Coord;
using openvdb::Vec3s;

namespace {

constexpr int L = 4;

/// The exshade fetch: the walk's density brick, the normal pack (ShadeExaggerated<4> itself).
struct ExshadeFetch {
    ShadeExaggerated<L> shade;
    explicit ExshadeFetch(const FrameContext& f) : shade(f) {}
    float density(const LatticePoint& p, const LatticeWalk& w)
    {
        return DensityBricks::sampleInLeaf(w.brick(), p.cell, p.u, p.v, p.w);
    }
    float operator()(const LatticePoint& p, double t, const LatticeWalk& w)
    {
        glm::vec3 n0;
        float terms[L];
        return shade(p, t, SampleSite{w.brickNumber(), w.leafOrigin()}, n0, terms);
    }
};

nanovdb::Vec3d indexPoint(const LatticePoint& p) // exact: the cell plus its float fractions
{
    return nanovdb::Vec3d(double(p.cell[0]) + p.u, double(p.cell[1]) + p.v, double(p.cell[2]) + p.w);
}

struct NanoGrids {
    nanovdb::GridHandle<nanovdb::HostBuffer> density, levels[L];
};

/// NanoVDB grids, one per channel, each sampled by its own cached trilinear sampler.
struct NanoGridsFetch {
    using FAcc = nanovdb::DefaultReadAccessor<float>;
    using VAcc = nanovdb::DefaultReadAccessor<nanovdb::Vec3f>;
    ShadeExaggerated<L> shade;
    FAcc dacc;
    nanovdb::SampleFromVoxels<FAcc, 1, true> dens;
    std::unique_ptr<VAcc> lacc[L];
    std::unique_ptr<nanovdb::SampleFromVoxels<VAcc, 1, true>> lev[L];
    NanoGridsFetch(const FrameContext& f, const NanoGrids& g)
        : shade(f), dacc(g.density.grid<float>()->getAccessor()), dens(dacc)
    {
        for (int i = 0; i < L; ++i) {
            lacc[i] = std::make_unique<VAcc>(g.levels[i].grid<nanovdb::Vec3f>()->getAccessor());
            lev[i] = std::make_unique<nanovdb::SampleFromVoxels<VAcc, 1, true>>(*lacc[i]);
        }
    }
    float density(const LatticePoint& p, const LatticeWalk&) { return dens(indexPoint(p)); }
    float operator()(const LatticePoint& p, double t, const LatticeWalk&)
    {
        Vec3s g[L];
        for (int i = 0; i < L; ++i) {
            const nanovdb::Vec3f v = (*lev[i])(indexPoint(p));
            g[i] = Vec3s(v[0], v[1], v[2]);
        }
        glm::vec3 n0;
        float terms[L];
        return shade.fromGradients(g, t, n0, terms);
    }
};

/// One int32 grid numbering every voxel of the density's leaves, and its side-car channels.
struct NanoIndex {
    nanovdb::GridHandle<nanovdb::HostBuffer> index;
    std::vector<float> density;    ///< by voxel number
    std::vector<Vec3s> records;    ///< L per voxel number: the levels' values (zero off level 0's set)
    float background = 0.0f;       ///< the density off its leaves
};

struct NanoIndexFetch {
    using IAcc = nanovdb::DefaultReadAccessor<int32_t>;
    ShadeExaggerated<L> shade;
    const NanoIndex& ix;
    IAcc acc;
    Coord cell{INT32_MIN, INT32_MIN, INT32_MIN};
    int32_t idx[8];
    NanoIndexFetch(const FrameContext& f, const NanoIndex& i) : shade(f), ix(i), acc(i.index.grid<int32_t>()->getAccessor()) {}
    void fetch(const Coord& c)
    {
        if (c == cell) return;
        cell = c;
        for (int k = 0; k < 8; ++k)
            idx[k] = acc.getValue(nanovdb::Coord(c[0] + ((k >> 2) & 1), c[1] + ((k >> 1) & 1), c[2] + (k & 1)));
    }
    float density(const LatticePoint& p, const LatticeWalk&)
    {
        fetch(p.cell);
        float v[8];
        for (int k = 0; k < 8; ++k) v[k] = idx[k] < 0 ? ix.background : ix.density[size_t(idx[k])];
        return blendCell(v, p.u, p.v, p.w);
    }
    float operator()(const LatticePoint& p, double t, const LatticeWalk&)
    {
        fetch(p.cell);
        const float wx[2] = {1.0f - p.u, p.u}, wy[2] = {1.0f - p.v, p.v}, wz[2] = {1.0f - p.w, p.w};
        Vec3s g[L] = {};
        for (int k = 0; k < 8; ++k) {
            if (idx[k] < 0) continue;
            const float wt = wx[(k >> 2) & 1] * wy[(k >> 1) & 1] * wz[k & 1];
            const Vec3s* r = &ix.records[size_t(idx[k]) * L];
            for (int i = 0; i < L; ++i) g[i] += wt * r[i];
        }
        glm::vec3 n0;
        float terms[L];
        return shade.fromGradients(g, t, n0, terms);
    }
};

/// The marcher of exshade-render's skipping path (render/integrate/integrator.h), colour and alpha only,
/// with the fetch as a parameter. Make(thread) builds a thread's fetch.
template<class Make>
std::vector<float> march(const Scene& scene, const Camera& cam, double termination, const Make& make)
{
    const openvdb::FloatGrid& density = *scene.stack().density;
    const auto& table = scene.table();
    const double dt = scene.stepWorld();
    const openvdb::BBoxd box = scene.indexBox(), marchBox = scene.marchBox();
    const openvdb::math::Transform& xf = density.transform();
    const openvdb::Vec3d i0 = xf.worldToIndex(openvdb::Vec3d(0.0)), ix = xf.worldToIndex(openvdb::Vec3d(1, 0, 0)) - i0,
                         iy = xf.worldToIndex(openvdb::Vec3d(0, 1, 0)) - i0, iz = xf.worldToIndex(openvdb::Vec3d(0, 0, 1)) - i0;
    const int W = cam.width(), H = cam.height(), tile = 16, tx = (W + tile - 1) / tile, ty = (H + tile - 1) / tile;
    std::vector<float> rgba(size_t(W) * H * 4, 0.0f);
    tbb::parallel_for(tbb::blocked_range<int>(0, tx * ty), [&](const tbb::blocked_range<int>& r) {
        auto fetch = make(); // by value (guaranteed elision): the thread's own
        LatticeWalk walk(scene.occupancy().tree(), &scene.bricks(), &scene.leafMap(), &scene.stack().density->tree());
        for (int ti = r.begin(); ti != r.end(); ++ti) {
            const int x0 = (ti % tx) * tile, y0 = (ti / tx) * tile;
            for (int py = y0; py < std::min(H, y0 + tile); ++py)
                for (int px = x0; px < std::min(W, x0 + tile); ++px) {
                    const Ray ray = cam.ray(px + 0.5, py + 0.5);
                    const openvdb::Vec3d ow(ray.origin.x, ray.origin.y, ray.origin.z), dw(ray.dir.x, ray.dir.y, ray.dir.z);
                    const openvdb::Vec3d oi = i0 + ow[0] * ix + ow[1] * iy + ow[2] * iz;
                    const openvdb::Vec3d di = dw[0] * ix + dw[1] * iy + dw[2] * iz;
                    int64_t ka, k0, k1;
                    if (!raySpan(oi, di, dt, box, &marchBox, ka, k0, k1)) continue;
                    const RayLattice lattice(oi, di, dt, ka);
                    fetch.shade.beginRay(ow, dw);
                    walk.begin(lattice, k0, k1);
                    float C[3] = {0, 0, 0}, A = 0.0f;
                    walk.visit([&](int64_t k, const LatticePoint& p, int) {
                        const auto c = table(fetch.density(p, walk));
                        if (c[3] <= 0.0f) return false;
                        const float s = fetch(p, double(k) * dt, walk);
                        const float w = (1.0f - A) * c[3];
                        for (int ch = 0; ch < 3; ++ch) C[ch] += w * c[ch] * s;
                        A += w;
                        return A >= termination;
                    });
                    float* o = &rgba[(size_t(py) * W + px) * 4];
                    o[0] = C[0], o[1] = C[1], o[2] = C[2], o[3] = A;
                }
        }
    });
    return rgba;
}

NanoIndex buildIndex(const stack::Stack& s)
{
    using namespace openvdb;
    NanoIndex out;
    const FloatGrid& d = *s.density;
    out.background = d.background();
    Int32Grid::Ptr index = Int32Grid::create(-1);
    index->setTransform(d.transform().copy());
    int32_t n = 0;
    auto acc = index->getAccessor();
    for (auto leaf = d.tree().cbeginLeaf(); leaf; ++leaf) { // every voxel of the leaf, active or not
        auto* il = acc.touchLeaf(leaf->origin());
        for (Index i = 0; i < FloatTree::LeafNodeType::SIZE; ++i) {
            il->setValueOn(i, n++);
            out.density.push_back(leaf->getValue(i));
        }
    }
    out.records.assign(size_t(n) * L, Vec3s(0.0f));
    std::vector<Vec3SGrid::ConstAccessor> lev;
    for (int i = 0; i < L; ++i) lev.push_back(s.levels[i]->getConstAccessor());
    for (auto it = index->tree().cbeginValueOn(); it; ++it) {
        const Coord c = it.getCoord();
        if (!lev[0].isValueOn(c)) continue; // off the normal set: no record (zero), as in the pack
        for (int i = 0; i < L; ++i) out.records[size_t(*it) * L + i] = lev[i].getValue(c);
    }
    out.index = nanovdb::openToNanoVDB(*index);
    return out;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

double maxDiff(const std::vector<float>& a, const std::vector<float>& b)
{
    double m = 0;
    for (size_t i = 0; i < a.size(); ++i) m = std::max(m, double(std::fabs(a[i] - b[i])));
    return m;
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 4 || (std::string(argv[3]) != "vtk" && std::string(argv[3]) != "default")) {
        std::fprintf(stderr, "usage: bench_nanovdb STACK.vdb TF vtk|default [ROUNDS]\n");
        return 2;
    }
    openvdb::initialize();
    const bool vtkCamera = std::string(argv[3]) == "vtk";
    const int rounds = argc > 4 ? std::max(1, std::atoi(argv[4])) : 7;
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
    auto st = std::make_shared<const stack::Stack>(stack::readStack(argv[1]));
    if (int(st->levels.size()) < L) {
        std::fprintf(stderr, "bench_nanovdb: %s holds fewer than %d levels\n", argv[1], L);
        return 1;
    }
    const auto vf = ValueFrame::of(st->info.thresholdLo, st->info.p99, st->info.valueMin, st->info.valueMax);
    const auto tf = TransferFunction::fromArgument(argv[2], vf);
    RenderOptions ro;
    ro.levels = ro.shade.levels = L;
    const Scene scene(st, tf, ro);
    if (scene.bricks().empty() || scene.leafMap().empty()) {
        std::fprintf(stderr, "bench_nanovdb: the scene has no bricks or leaf map\n");
        return 1;
    }
    CameraOptions co;
    if (vtkCamera) bench::useVtkGround(co); // VTK's ground (bench_peers.py)
    const Camera cam = cameraFor(scene, co);
    FrameContext f{scene, ro, ro.shade, glm::vec3(glm::normalize(cam.toWorld(glm::normalize(ro.light))))};

    Timer t;
    NanoGrids grids;
    grids.density = nanovdb::openToNanoVDB(*st->density);
    for (int i = 0; i < L; ++i) grids.levels[i] = nanovdb::openToNanoVDB(*st->levels[i]);
    const double tGrids = t.seconds();
    size_t bytesGrids = grids.density.size();
    for (int i = 0; i < L; ++i) bytesGrids += grids.levels[i].size();
    t.reset();
    const NanoIndex index = buildIndex(*st);
    const double tIndex = t.seconds();
    const size_t bytesIndex = index.index.size() + index.density.size() * sizeof(float) + index.records.size() * sizeof(Vec3s);

    std::vector<double> tr, te, tg, ti;
    std::vector<float> ref, ie, ig, ii;
    for (int r = 0; r < rounds; ++r) {
        t.reset();
        const Image img = render::render(scene, cam, ro);
        tr.push_back(t.seconds());
        ref = img.rgba;
        t.reset();
        ie = march(scene, cam, ro.termination, [&] { return ExshadeFetch(f); });
        te.push_back(t.seconds());
        t.reset();
        ig = march(scene, cam, ro.termination, [&] { return NanoGridsFetch(f, grids); });
        tg.push_back(t.seconds());
        t.reset();
        ii = march(scene, cam, ro.termination, [&] { return NanoIndexFetch(f, index); });
        ti.push_back(t.seconds());
    }
    std::printf("stack %s, tf %s, camera %s, 512x512, step %.2f voxel, exaggerated %d levels, 2 threads, %d interleaved rounds (medians)\n\n",
                argv[1], argv[2], argv[3], ro.step, L, rounds);
    const NormalPack& pack = scene.normals();
    const size_t bytesExshade = pack.voxels * size_t(pack.levels) * sizeof(Vec3s) + pack.bricks * DensityBricks::kSize * 8;
    std::printf("| fetch | frame s | / exshade harness | build s | memory MB | max difference from exshade-render |\n");
    std::printf("|---|---|---|---|---|---|\n");
    const double base = median(te);
    std::printf("| exshade-render (render()) | %.4f | %.2fx | (scene) | (scene) | 0 |\n", median(tr), median(tr) / base);
    std::printf("| exshade: bricks + normal pack | %.4f | 1.00x | (scene) | %.0f | %.2g |\n", base, bytesExshade / 1048576.0,
                maxDiff(ie, ref));
    std::printf("| NanoVDB grids: float + 4 Vec3f, cached trilinear samplers | %.4f | %.2fx | %.3f | %.0f | %.2g |\n", median(tg),
                median(tg) / base, tGrids, bytesGrids / 1048576.0, maxDiff(ig, ref));
    std::printf("| NanoVDB int32 index grid + side-car density and levels | %.4f | %.2fx | %.3f | %.0f | %.2g |\n", median(ti),
                median(ti) / base, tIndex, bytesIndex / 1048576.0, maxDiff(ii, ref));
    return 0;
}
