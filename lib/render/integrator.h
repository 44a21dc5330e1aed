// exshade/render/integrator.h — front-to-back compositing along each pixel's ray.
// Contract: a pixel's ray is clipped (slabs) to the density's active index box, which fixes its
// sample lattice t_k = k dt from the eye (render/lattice.h: fixed point, anchored at the box's
// first lattice point, with skipping or without); with Skip the ray is clipped to the scene's
// march box too (outside it every sample is transparent), and the lattice points sampled are
// those LatticeWalk visits (render/traversal.h: exactly the ones in active occupancy cells),
// without, every one: the occupancy is built so that the points skipped have zero opacity, so
// the image is the same. Opacity comes from the step-corrected table, colour times the shader's
// shade; compositing is front to back with early termination at `termination`. A shader with
// kBatch > 1 shades that many samples of a ray at once (push, then run): the opacity, which never
// depends on the shade, is composited sample by sample, and the colours are added in sample
// order when the batch is shaded, so the sums are those of one sample at a time. The loop is
// templated on the shader, on skipping, on term layers and on the depth and N sums (Aux: only
// when a plane beyond the colour is asked for), so it carries no invariant branch.
// Tiles are independent: the image does not depend on which thread marches which tile.
#pragma once
#include "common/progress.h"
#include "render/shaders.h"
#include "render/lattice.h"
#include "render/traversal.h"
#include <tbb/blocked_range.h>
#include <cmath>
#include <vector>

namespace exshade::render::detail {

/// Clips the ray o + t d (index space) to `box` (slabs): false when it misses. Locals
/// throughout, so the slabs' max and min chains stay in registers.
inline bool clipRay(const Vec3d& o, const Vec3d& d, const BBoxd& box, double& t0out, double& t1out)
{
    double t0 = 0.0, t1 = INFINITY;
    for (int a = 0; a < 3; ++a) {
        if (std::fabs(d[a]) < 1e-300) { // parallel to the slab
            if (o[a] < box.min()[a] || o[a] > box.max()[a]) return false;
            continue;
        }
        double ta = (box.min()[a] - o[a]) / d[a], tb = (box.max()[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    t0out = t0;
    t1out = t1;
    return t1 >= t0;
}

/// floor(x) and ceil(x) for |x| < 2^63, inline (a libm call otherwise, without SSE4.1).
inline int64_t floorToInt(double x)
{
    const int64_t k = int64_t(x); // toward zero
    return double(k) > x ? k - 1 : k;
}
inline int64_t ceilToInt(double x)
{
    const int64_t k = int64_t(x);
    return double(k) < x ? k + 1 : k;
}

/// raySpan's first stage: ka, the first lattice index of the ray o + t d (step dt) in
/// `indexBox` (the lattice's anchor), and [k0, k1] = [ka, kb], its lattice indices in the box;
/// false when there is none.
inline bool anchorSpan(const Vec3d& o, const Vec3d& d, double dt, const BBoxd& indexBox, int64_t& ka, int64_t& k0,
                       int64_t& k1)
{
    double t0, t1;
    if (!clipRay(o, d, indexBox, t0, t1)) return false;
    ka = ceilToInt(t0 / dt);
    k0 = ka;
    k1 = floorToInt(t1 / dt);
    return k1 >= k0;
}

/// raySpan's second stage: [k0, k1] (anchorSpan's, anchored at ka) cut to `marchBox`, widened by
/// the lattice's largest drift from the double ray ((kb - ka + 1) 2^-25 voxel, render/lattice.h)
/// and by a step at each end, so that it keeps every k whose lattice point lies in the march box.
/// The slabs are cut by multiplying with reciprocals (within a few ulps of dividing: far inside
/// the step's margin), so a ray pays 4 divisions here instead of 8. False when nothing is left.
inline bool cutSpan(const Vec3d& o, const Vec3d& d, double dt, const BBoxd& marchBox, int64_t ka, int64_t& k0,
                    int64_t& k1)
{
    const double drift = double(k1 - ka + 2) / RayLattice::kOne + 1e-6; // twice the bound, and double rounding
    double s0 = 0.0, s1 = INFINITY;
    for (int a = 0; a < 3; ++a) {
        const double lo = marchBox.min()[a] - drift, hi = marchBox.max()[a] + drift;
        if (std::fabs(d[a]) < 1e-300) { // parallel to the slab
            if (o[a] < lo || o[a] > hi) return false;
            continue;
        }
        const double inv = 1.0 / d[a];
        const double ta = (lo - o[a]) * inv, tb = (hi - o[a]) * inv;
        s0 = std::max(s0, std::min(ta, tb));
        s1 = std::min(s1, std::max(ta, tb));
    }
    if (!(s1 >= s0)) return false;
    const double invDt = 1.0 / dt;
    k0 = std::max(k0, ceilToInt(s0 * invDt) - 1);
    k1 = std::min(k1, floorToInt(s1 * invDt) + 1);
    return k1 >= k0;
}

/// The lattice span of the ray o + t d (index space), step dt: ka, the first lattice index in
/// `indexBox` (the lattice's anchor), and [k0, k1] to march; false when there is none. Without
/// `marchBox`, [k0, k1] is the index box's [ka, kb] (anchorSpan); with it, that span cut to the
/// march box with a margin (cutSpan), so skipping drops only points outside the march box.
inline bool raySpan(const Vec3d& o, const Vec3d& d, double dt, const BBoxd& indexBox, const BBoxd* marchBox,
                    int64_t& ka, int64_t& k0, int64_t& k1)
{
    if (!anchorSpan(o, d, dt, indexBox, ka, k0, k1)) return false;
    return !marchBox || cutSpan(o, d, dt, *marchBox, ka, k0, k1);
}

/// The smallest float whose value is at least `termination` (a finite double): for every float A,
/// A >= stopOpacity(termination) exactly when double(A) >= termination.
inline float stopOpacity(double termination)
{
    float f = float(termination); // the nearest float, below or above
    if (double(f) < termination) f = std::nextafter(f, INFINITY);
    return f;
}

struct TileStats {
    uint64_t samples = 0, shaded = 0, jumps = 0;
};

/// Marches every pixel of the tiles in [r.begin(), r.end()) with shader S. Layers: the term
/// layers (and albedo) are composited; Aux: the depth and N planes the options ask for are (true
/// with Layers). Without Aux the loop makes only the colour and opacity.
template<class S, bool Skip, bool Layers, bool Aux>
void marchTiles(const FrameContext& f, const Camera& camera, const tbb::blocked_range<int>& r, int tilesX, int tile,
                Image& img, TileStats& ts, Progress& bar)
{
    const auto& scene = f.scene;
    const FloatGrid& density = *scene.stack().density;
    const auto& table = scene.table();
    const double dt = scene.stepWorld();
    // every ray is anchored in the density's box; skipping clips to the occupancy's march box too
    const BBoxd& box = scene.indexBox();
    const BBoxd& marchBox = scene.marchBox();
    if (Skip && !scene.anyVisible()) { // every pixel stays clear
        bar.add(uint64_t(r.size()));
        return;
    }
    const math::Transform& xf = density.transform();
    const bool linear = xf.isLinear();
    const Vec3d i0 = xf.worldToIndex(Vec3d(0.0)), ix = xf.worldToIndex(Vec3d(1, 0, 0)) - i0,
                iy = xf.worldToIndex(Vec3d(0, 1, 0)) - i0, iz = xf.worldToIndex(Vec3d(0, 0, 1)) - i0;
    const float stopAt = stopOpacity(f.options.termination); // a float compare in the loop
    const bool depthLayer = f.options.depthLayer, normalLayer = f.options.normalLayer; // their planes exist
    const int W = camera.width(), H = camera.height();
    const size_t plane = size_t(W) * H * 3;

    Trilinear<FloatGrid> dens(density);
    S shade(f);
    constexpr int B = S::kBatch;
    const int nterms = Layers ? shade.termCount() : 0;
    LatticeWalk walk(scene.occupancy().tree(), &scene.bricks(), &scene.leafMap(), Skip ? &density.tree() : nullptr);
    float terms[shading::kMaxLevels];
    uint64_t nSamples = 0, nShaded = 0; // in registers, added to ts at the end
    // a tile row's rays are set up first, stage by stage over the row's pixels, then marched:
    // one ray's set-up (camera ray, map to index space, two clips, lattice) is a chain of about
    // 20 divisions and a square root, and staging lets the processor overlap the row's chains
    // instead of waiting out each one (the formulas are raySpan's, so the spans are its spans)
    struct RaySetup {
        Vec3d ow, dw;
        RayLattice lattice;
        int64_t k0, k1;
        int px;
    };
    const size_t rowMax = size_t(std::max(tile, 1));
    std::vector<RaySetup> row(rowMax);
    std::vector<Vec3d> rowOi(rowMax), rowDi(rowMax); // the row's rays in index space
    std::vector<int64_t> rowKa(rowMax), rowK0(rowMax), rowK1(rowMax);
    std::vector<int> live(rowMax);
    std::vector<Ray> rowRays(rowMax);
    for (int ti = r.begin(); ti != r.end(); ++ti) {
        const int x0 = (ti % tilesX) * tile, y0 = (ti / tilesX) * tile;
        const int nx = std::min(W, x0 + tile) - x0;
        for (int py = y0; py < std::min(H, y0 + tile); ++py) {
            camera.rowRays(x0 + 0.5, py + 0.5, nx, rowRays.data());
            for (int i = 0; i < nx; ++i) { // the camera's rays, in world and index space
                const Ray& ray = rowRays[size_t(i)];
                const Vec3d ow(ray.origin.x, ray.origin.y, ray.origin.z), dw(ray.dir.x, ray.dir.y, ray.dir.z);
                // a linear map (every map but a frustum) is applied as its matrix: no virtual calls
                rowOi[size_t(i)] = linear ? i0 + ow[0] * ix + ow[1] * iy + ow[2] * iz : xf.worldToIndex(ow);
                rowDi[size_t(i)] = linear ? dw[0] * ix + dw[1] * iy + dw[2] * iz : xf.worldToIndex(ow + dw) - rowOi[size_t(i)];
            }
            int nlive = 0; // the index box: each ray's anchor and span (anchorSpan)
            for (int i = 0; i < nx; ++i) {
                const size_t j = size_t(i);
                if (anchorSpan(rowOi[j], rowDi[j], dt, box, rowKa[j], rowK0[j], rowK1[j])) live[size_t(nlive++)] = i;
            }
            if (Skip) { // with skipping, cut to the march box (cutSpan)
                int kept = 0;
                for (int q = 0; q < nlive; ++q) {
                    const size_t j = size_t(live[size_t(q)]);
                    if (cutSpan(rowOi[j], rowDi[j], dt, marchBox, rowKa[j], rowK0[j], rowK1[j])) live[size_t(kept++)] = int(j);
                }
                nlive = kept;
            }
            int nrays = 0;
            for (int q = 0; q < nlive; ++q) {
                const size_t j = size_t(live[size_t(q)]);
                const Ray& ray = rowRays[j];
                row[size_t(nrays++)] = RaySetup{Vec3d(ray.origin.x, ray.origin.y, ray.origin.z),
                                                Vec3d(ray.dir.x, ray.dir.y, ray.dir.z),
                                                RayLattice(rowOi[j], rowDi[j], dt, rowKa[j]), rowK0[j], rowK1[j], x0 + int(j)};
            }
            for (int ri = 0; ri < nrays; ++ri) {
                const RaySetup& rs = row[size_t(ri)];
                const Vec3d &ow = rs.ow, &dw = rs.dw;
                const RayLattice& lattice = rs.lattice;
                const int64_t k0 = rs.k0, k1 = rs.k1;
                const int px = rs.px;
                shade.beginRay(ow, dw);
                float C[3] = {0, 0, 0}, A = 0.0f, wDepth = 0.0f, sDepth = 0.0f;
                float alb[3] = {0, 0, 0}, lay[shading::kMaxLevels][3] = {};
                glm::vec3 sNormal(0.0f), n0;
                // a batched shader's lanes (S::kBatch > 1): each pushed sample's opacity is
                // composited at once (it never depends on the shade), its colour weights wait in
                // bw and bwc until the batch is shaded, and are added in sample order, so every
                // sum is the one the unbatched loop makes
                float bw[B], bwc[B][3];
                const auto flush = [&](auto& batched) { // generic: instantiated only where called
                    float s[B], tb[shading::kMaxLevels][B];
                    glm::vec3 nb[B];
                    const int n = batched.pending();
                    batched.run(s, Aux ? nb : nullptr, Layers ? tb : nullptr);
                    for (int j = 0; j < n; ++j) {
                        for (int ch = 0; ch < 3; ++ch) C[ch] += bwc[j][ch] * s[j];
                        if (Layers) {
                            for (int ch = 0; ch < 3; ++ch) alb[ch] += bwc[j][ch];
                            for (int i = 0; i < nterms; ++i)
                                for (int ch = 0; ch < 3; ++ch) lay[i][ch] += bwc[j][ch] * tb[i][j];
                        }
                        if (Aux) sNormal += bw[j] * nb[j];
                    }
                };
                // one sample at lattice index k, point p (with skipping, in the walk's leaf, whose
                // brick holds its cell); true once the ray's opacity reaches the termination
                const auto sample = [&](int64_t k, const LatticePoint& p, int offset) EXSHADE_ALWAYS_INLINE_LAMBDA {
                    const double t = double(k) * dt;
                    // with skipping, the walk's leaf has a block (a brick, or one it gathered):
                    // no tree access, and no call in the loop (which would keep the ray's sums in
                    // memory, every vector register being the caller's to save)
                    float v;
                    if constexpr (Skip) v = DensityBricks::sampleAt(walk.brick(), offset, p.u, p.v, p.w);
                    else v = dens(p.cell, p.u, p.v, p.w);
                    ++nSamples;
                    const auto c = table(v);
                    if (c[3] <= 0.0f) return false;
                    ++nShaded;
                    const SampleSite site{Skip ? walk.brickNumber() : -1, walk.leafOrigin(), Skip ? offset : -1};
                    const float w = (1.0f - A) * c[3];
                    if constexpr (B > 1) { // the shade later, with the batch's other lanes
                        const int j = shade.push(p, t, site);
                        bw[j] = w;
                        for (int ch = 0; ch < 3; ++ch) bwc[j][ch] = w * c[ch];
                        if (j + 1 == B) flush(shade);
                    } else {
                        const float s = shade(p, t, site, n0, terms);
                        C[0] += w * c[0] * s;
                        C[1] += w * c[1] * s;
                        C[2] += w * c[2] * s;
                        if (Layers) {
                            const float wc[3] = {w * c[0], w * c[1], w * c[2]};
                            for (int ch = 0; ch < 3; ++ch) alb[ch] += wc[ch];
                            for (int j = 0; j < nterms; ++j)
                                for (int ch = 0; ch < 3; ++ch) lay[j][ch] += wc[ch] * terms[j];
                        }
                        if (Aux && S::kNormals) sNormal += w * n0;
                    }
                    A += w;
                    if (Aux) {
                        sDepth += w * float(t);
                        wDepth += w;
                    }
                    return A >= stopAt;
                };
                if (Skip) {
                    walk.begin(lattice, k0, k1);
                    walk.visit(sample);
                } else {
                    RayLattice::Fixed P[3];
                    lattice.at(k0, P);
                    for (int64_t k = k0; k <= k1; ++k) {
                        if (sample(k, RayLattice::point(P), -1)) break;
                        lattice.step(P);
                    }
                }
                if constexpr (B > 1) {
                    if (shade.pending() > 0) flush(shade);
                }
                const size_t pi = size_t(py) * W + px;
                img.rgba[pi * 4 + 0] = C[0];
                img.rgba[pi * 4 + 1] = C[1];
                img.rgba[pi * 4 + 2] = C[2];
                img.rgba[pi * 4 + 3] = A;
                if (Aux && depthLayer) img.depth[pi] = wDepth > 0.0f ? sDepth / wDepth : 0.0f;
                const float nl = Aux && normalLayer ? glm::length(sNormal) : 0.0f;
                if (nl > 1e-6f) {
                    img.normal[pi * 3 + 0] = sNormal.x / nl;
                    img.normal[pi * 3 + 1] = sNormal.y / nl;
                    img.normal[pi * 3 + 2] = sNormal.z / nl;
                }
                if (Layers) {
                    for (int ch = 0; ch < 3; ++ch) img.albedo[pi * 3 + ch] = alb[ch];
                    for (int j = 0; j < nterms; ++j)
                        for (int ch = 0; ch < 3; ++ch) img.terms[j * plane + pi * 3 + ch] = lay[j][ch];
                }
            }
        }
        bar.add(1);
    }
    ts.samples += nSamples;
    ts.shaded += nShaded;
    if (Skip) ts.jumps += walk.jumps();
}

} // namespace exshade::render::detail
