// exshade/render/march/ray_span.h — a ray's lattice span: where it meets the boxes it is marched in.
// Contract: a pixel's ray is clipped (slabs) to the density's active index box, which fixes its
// sample lattice t_k = k dt from the eye (march/lattice.h: fixed point, anchored at the box's
// first lattice point, with skipping or without); with skipping the span is cut to the scene's
// march box too, with a margin, so that it keeps every lattice point inside that box (outside it
// every sample is transparent). stopOpacity turns the termination opacity into the float the
// integrator compares with.
#pragma once
#include "common/inline.h"
#include "render/march/lattice.h"
#include <openvdb/openvdb.h>
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace exshade::render::detail {

using openvdb::BBoxd;
using openvdb::Vec3d;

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
EXSHADE_NOINLINE inline bool anchorSpan(const Vec3d& o, const Vec3d& d, double dt, const BBoxd& indexBox, int64_t& ka, int64_t& k0,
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
/// the lattice's largest drift from the double ray ((kb - ka + 1) 2^-25 voxel, render/march/lattice.h)
/// and by a step at each end, so that it keeps every k whose lattice point lies in the march box.
/// The slabs are cut by multiplying with reciprocals (within a few ulps of dividing: far inside
/// the step's margin), so a ray pays 4 divisions here instead of 8. False when nothing is left.
EXSHADE_NOINLINE inline bool cutSpan(const Vec3d& o, const Vec3d& d, double dt, const BBoxd& marchBox, int64_t ka, int64_t& k0,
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

} // namespace exshade::render::detail
