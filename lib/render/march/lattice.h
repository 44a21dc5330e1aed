// exshade/render/march/lattice.h — a ray's sample lattice in fixed-point index coordinates.
// Contract: a ray in index space, p(t) = o + t d, is sampled at t_k = k dt. The lattice holds its
// points as 64-bit fixed-point numbers with kFracBits fractional bits, anchored at a lattice
// index ka: P(k) = A + (k - ka) S, A = round(p(t_ka) 2^kFracBits), S = round(dt d 2^kFracBits),
// in exact integer arithmetic, so a point is the same whether it is reached by stepping
// (P += S), by a jump (at(k)) or from either end, and a sample's cell and fractions are a shift
// and a mask away (no floor, no double arithmetic per sample). P(k) lies within
// |k - ka| 2^-(kFracBits+1) + 2^-(kFracBits+1) voxel of p(t_k) on each axis (2^-25 per step:
// 3e-5 voxel after 1000 steps). The fractions are exact in float (24 bits). Coordinates must
// lie within OpenVDB's index range (|x| < 2^31) along the marched span: the anchor is a point
// of the marched box, and a span is at most the box's diagonal, so |P| < 2^57.
#pragma once
#include <openvdb/openvdb.h>
#include <cmath>
#include <cstdint>

namespace exshade::render {

/// A sample's place in index space: its cell floor(p) and the fractions p - floor(p) in [0, 1).
struct LatticePoint {
    openvdb::Coord cell;
    float u = 0.0f, v = 0.0f, w = 0.0f;
};

class RayLattice {
public:
    static constexpr int kFracBits = 24;
    static constexpr double kOne = double(int64_t(1) << kFracBits);
    using Fixed = int64_t;

    RayLattice() = default;
    /// The lattice of p(t) = origin + t dir, step dt, anchored at lattice index ka.
    RayLattice(const openvdb::Vec3d& origin, const openvdb::Vec3d& dir, double dt, int64_t ka)
        : mO(origin), mD(dir), mDt(dt), mKa(ka)
    {
        const openvdb::Vec3d a = origin + (double(ka) * dt) * dir;
        for (int i = 0; i < 3; ++i) {
            mA[i] = toFixed(a[i]);
            mS[i] = toFixed(dt * dir[i]);
        }
    }
    /// x in fixed point, rounded to nearest (halves away from zero); inline, no libm call.
    static Fixed toFixed(double x)
    {
        const double s = x * kOne;
        return Fixed(s + (s >= 0.0 ? 0.5 : -0.5));
    }

    const openvdb::Vec3d& origin() const { return mO; }
    const openvdb::Vec3d& dir() const { return mD; }
    double dt() const { return mDt; }
    const Fixed* stepFixed() const { return mS; }

    /// P(k), exactly.
    void at(int64_t k, Fixed P[3]) const
    {
        const int64_t n = k - mKa;
        for (int i = 0; i < 3; ++i) P[i] = mA[i] + n * mS[i];
    }
    /// P += S: the next lattice point, exactly at(k + 1) when P was at(k).
    void step(Fixed P[3]) const
    {
        for (int i = 0; i < 3; ++i) P[i] += mS[i];
    }
    static int cellOf(Fixed x) { return int(x >> kFracBits); } ///< floor (arithmetic shift)
    static float fraction(Fixed x)
    {
        return float(int32_t(x & ((Fixed(1) << kFracBits) - 1))) * float(1.0 / kOne); // exact
    }
    static LatticePoint point(const Fixed P[3])
    {
        LatticePoint p;
        p.cell = openvdb::Coord(cellOf(P[0]), cellOf(P[1]), cellOf(P[2]));
        p.u = fraction(P[0]);
        p.v = fraction(P[1]);
        p.w = fraction(P[2]);
        return p;
    }
    /// The lattice point k in index space (for checks: the marcher never needs it).
    openvdb::Vec3d indexPoint(int64_t k) const
    {
        Fixed P[3];
        at(k, P);
        return openvdb::Vec3d(double(P[0]) / kOne, double(P[1]) / kOne, double(P[2]) / kOne);
    }

private:
    openvdb::Vec3d mO{0.0}, mD{0.0};
    double mDt = 1.0;
    int64_t mKa = 0;
    Fixed mA[3] = {0, 0, 0}, mS[3] = {0, 0, 0};
};

} // namespace exshade::render
