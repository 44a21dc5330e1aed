#include "stack/smooth.h"
#include "common/error.h"
#include "common/names.h"
#include <openvdb/tree/LeafManager.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <vector>

namespace exshade::stack {

using namespace openvdb;

namespace {
constexpr NameTable<Filter, 3> kFilters{
    {{Filter::Gaussian, "gaussian"}, {Filter::Bilateral, "bilateral"}, {Filter::GaussianDirect, "gaussian-direct"}}};
} // namespace

Filter parseFilter(const std::string& name) { return parseName(kFilters, name, "--filter", "filter"); }
std::string filterName(Filter f) { return nameOf(kFilters, f); }
std::string filterNames() { return namesOf(kFilters); }

void SmoothOptions::validate() const
{
    if (levels < 1 || levels > kMaxLevels) throw UsageError("--levels must be in [1, " + std::to_string(kMaxLevels) + "]");
    if (!(scale >= 0.0 && std::isfinite(scale))) throw UsageError("--scale must be a finite world length >= 0 (0: automatic)");
    if (!(rangeSigma > 0.0 && rangeSigma <= 10.0)) throw UsageError("--range-sigma must be in (0, 10]");
    if (!(densitySigma >= 0.0)) throw UsageError("--density-sigma must be >= 0");
}

double defaultScale(double visibleDiagonal, double minSpacing) { return std::max(visibleDiagonal / 256.0, minSpacing); }

double levelSigma(double scale, int i) { return scale * std::sqrt((std::pow(4.0, i) - 1.0) / 3.0); }

AxisKernel levelKernel(double scale, int i, const Vec3d& spacing)
{
    AxisKernel k;
    for (int a = 0; a < 3; ++a) {
        const double voxels = scale * std::ldexp(1.0, i) / spacing[a]; // this step's sigma, in voxels
        // a stride far beyond any grid would overflow coordinates: cap it (the kernel then spans
        // at least 2^20 voxels, far more than any volume exshade can hold)
        k.stride[a] = int(std::clamp(std::lround(std::min(voxels, double(1 << 20))), 1L, 1L << 20));
        k.sigma[a] = voxels / k.stride[a];
    }
    return k;
}

namespace {

/// Gaussian weights exp(-d^2 / 2 sigma^2) for taps d = -R .. R.
std::vector<float> gaussianTaps(double sigma, int R)
{
    std::vector<float> w(size_t(2 * R + 1));
    for (int d = -R; d <= R; ++d) w[size_t(d + R)] = float(std::exp(-0.5 * d * d / (sigma * sigma)));
    return w;
}

/// The taps a cascade step reads on each axis: the 5 of the kernel (d = -2 .. 2) at its stride, or
/// (dense) where the step's sigma exceeds 1.5 voxels, 9 (d = -4 .. 4) at half that stride, out to
/// the same 2 sigma. Half the stride leaves no holes for the input's own smoothness to fill: the
/// sparse comb's departures from a Gaussian, laid out along the grid's axes, are what exaggerated
/// shading's gain turns into a mottling on smooth surfaces (docs/LOOK.md).
struct AxisTaps {
    std::array<int, 3> stride{1, 1, 1}, half{2, 2, 2};
    std::array<double, 3> sigma{1.0, 1.0, 1.0}; ///< in strides
};
AxisTaps axisTaps(const AxisKernel& k, bool dense)
{
    AxisTaps t;
    for (size_t a = 0; a < 3; ++a) {
        t.stride[a] = k.stride[a];
        t.sigma[a] = k.sigma[a];
        const double voxels = k.sigma[a] * k.stride[a];
        if (dense && voxels > 1.5) {
            t.half[a] = 4;
            t.stride[a] = int(std::max(1L, std::lround(voxels / 2.0)));
            t.sigma[a] = voxels / t.stride[a];
        }
    }
    return t;
}

/// The rest of one voxel's filtering: renormalize, or fall back to the centre normal.
inline Vec3s finish(const Vec3s& sum, float weight, const Vec3s& centre)
{
    const float len = sum.length();
    if (weight > 0.0f && len > 1e-3f * weight) return sum / len;
    return centre;
}

Vec3SGrid::Ptr emptyLike(const Vec3SGrid& in)
{
    auto out = in.deepCopy();
    out->setVectorType(VEC_COVARIANT_NORMALIZE);
    return out;
}

/// The range weight of the bilateral filters, exp(-|n - n'|^2 / (2 sigma_r^2)) on unit normals,
/// where |n - n'|^2 = 2 (1 - c) with c = n.n', tabulated over c in [0, 1] (c <= 0 is dropped by the
/// facing guard before it is looked up).
constexpr int kLut = 1024; ///< entries of the range-weight table
struct RangeTable {
    std::array<float, kLut + 2> w;
    explicit RangeTable(double rangeSigma)
    {
        for (int i = 0; i <= kLut + 1; ++i) {
            const double c = std::min(1.0, double(i) / kLut);
            w[size_t(i)] = float(std::exp(-2.0 * (1.0 - c) / (2.0 * rangeSigma * rangeSigma)));
        }
    }
    float operator()(float c) const
    {
        const float f = std::clamp(c, 0.0f, 1.0f) * kLut;
        const int i0 = int(f);
        return w[size_t(i0)] + (f - float(i0)) * (w[size_t(i0) + 1] - w[size_t(i0)]);
    }
};

/// One separable Gaussian pass along `axis`, masked, with the facing guard: taps d = -R .. R
/// (w.size() = 2R + 1) at d * stride voxels: the cascade's taps (axisTaps), or gaussian-direct's
/// every voxel out to 3 sigma. Magnitudes are kept (no renormalization),
/// so the separable product stays a weighted mean; the caller renormalizes after the last pass.
Vec3SGrid::Ptr gaussianPass(const Vec3SGrid& in, int axis, int stride, const std::vector<float>& w)
{
    const int R = int(w.size() / 2);
    auto out = emptyLike(in);
    tree::LeafManager<Vec3STree> leaves(out->tree());
    leaves.foreach([&](Vec3STree::LeafNodeType& leaf, size_t) {
        auto acc = in.getConstAccessor();
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const Coord c = it.getCoord();
            const Vec3s n = acc.getValue(c);
            Vec3s sum(0.0f);
            float wsum = 0.0f;
            for (int d = -R; d <= R; ++d) {
                Coord p = c;
                p[axis] += d * stride;
                Vec3s m;
                if (!acc.probeValue(p, m)) continue;
                if (m.dot(n) <= 0.0f && !(n == Vec3s(0.0f))) continue;
                if (m == Vec3s(0.0f)) continue;
                sum += w[size_t(d + R)] * m;
                wsum += w[size_t(d + R)];
            }
            it.setValue(wsum > 0.0f ? sum / wsum : n);
        }
    });
    return out;
}

/// Every value of `g` scaled to unit length, in place (values shorter than 1e-6 become zero: no
/// information). `fallback` (optional): where the length is below 1e-3, its value instead.
void renormalize(Vec3SGrid& g, const Vec3SGrid* fallback)
{
    tree::LeafManager<Vec3STree> leaves(g.tree());
    leaves.foreach([&](Vec3STree::LeafNodeType& leaf, size_t) {
        std::optional<Vec3SGrid::ConstAccessor> acc;
        if (fallback) acc.emplace(fallback->getConstAccessor());
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const Vec3s v = *it;
            const float len = v.length();
            if (acc) it.setValue(len > 1e-3f ? v / len : acc->getValue(it.getCoord()));
            else it.setValue(len > 1e-6f ? v / len : Vec3s(0.0f));
        }
    });
}

/// The neighbourhood of one leaf that the bilateral kernel reads (taps d = -H .. H a side on each
/// axis, H = half[a]), gathered once into a dense buffer so each voxel's taps read memory instead
/// of the tree. Along each axis of stride s the buffer holds, for s < 8, the contiguous span
/// [origin - H s, origin + 7 + H s]; for s >= 8, the 2H + 1 8-voxel blocks origin + d s (they no
/// longer overlap).
struct Neighbourhood {
    std::array<int, 3> stride{1, 1, 1}, half{2, 2, 2}, len{0, 0, 0};
    std::vector<float> nx, ny, nz; ///< normal components; zero where inactive (no information)
    std::vector<float> rho;        ///< density, for the joint bilateral

    int index(int a, int x, int d) const
    {
        return stride[a] < 8 ? x + (d + half[a]) * stride[a] : (d + half[a]) * 8 + x;
    }
    int globalOffset(int a, int idx) const
    {
        return stride[a] < 8 ? idx - half[a] * stride[a] : (idx % 8) + (idx / 8 - half[a]) * stride[a];
    }

    void gather(const Coord& origin, const Vec3SGrid::ConstAccessor& acc, const FloatGrid::ConstAccessor* dacc)
    {
        for (int a = 0; a < 3; ++a) len[a] = stride[a] < 8 ? 8 + 2 * half[a] * stride[a] : 8 * (2 * half[a] + 1);
        const size_t total = size_t(len[0]) * len[1] * len[2];
        nx.resize(total);
        ny.resize(total);
        nz.resize(total);
        if (dacc) rho.resize(total);
        size_t i = 0;
        for (int z = 0; z < len[2]; ++z)
            for (int y = 0; y < len[1]; ++y)
                for (int x = 0; x < len[0]; ++x, ++i) {
                    const Coord p(origin[0] + globalOffset(0, x), origin[1] + globalOffset(1, y), origin[2] + globalOffset(2, z));
                    Vec3s m;
                    const bool on = acc.probeValue(p, m) && !(m == Vec3s(0.0f));
                    if (!on) m = Vec3s(0.0f);
                    nx[i] = m[0];
                    ny[i] = m[1];
                    nz[i] = m[2];
                    if (dacc) rho[i] = on ? dacc->getValue(p) : 0.0f;
                }
    }
    size_t at(int x, int y, int z) const { return (size_t(z) * len[1] + y) * len[0] + x; }
    /// The buffer offset of tap (dx, dy, dz) from its centre: the same for every voxel of the leaf.
    long offset(int dx, int dy, int dz) const
    {
        auto step = [&](int a) { return long(stride[a] < 8 ? stride[a] : 8); };
        return (long(dz) * step(2) * len[1] + long(dy) * step(1)) * len[0] + long(dx) * step(0);
    }
};

/// The taps of one voxel over a gathered neighbourhood, branch-light: a tap with no normal
/// (stored as zero) or one facing away (c <= 0) gets weight 0.
struct Kernel {
    const Neighbourhood& nb;
    size_t ci;
    Vec3s n;
    const long* offset;
    const float* spatial;
    int taps;
    const RangeTable& lut;
    float invTwoDs2;

    template<bool HasN, bool Joint>
    void accumulate(Vec3s& sum, float& wsum) const
    {
        const float *X = nb.nx.data() + ci, *Y = nb.ny.data() + ci, *Z = nb.nz.data() + ci;
        const float rho0 = Joint ? nb.rho[ci] : 0.0f;
        float sx = 0, sy = 0, sz = 0, ws = 0;
        for (int t = 0; t < taps; ++t) {
            const long o = offset[t];
            const float mx = X[o], my = Y[o], mz = Z[o];
            float w = spatial[t];
            if (HasN) {
                const float c = mx * n[0] + my * n[1] + mz * n[2];
                w = c > 0.0f ? w * lut(c) : 0.0f;
            } else {
                w = (mx != 0.0f || my != 0.0f || mz != 0.0f) ? w : 0.0f;
            }
            if (Joint) {
                const float dr = nb.rho[ci + o] - rho0;
                w *= std::exp(-dr * dr * invTwoDs2);
            }
            sx += w * mx;
            sy += w * my;
            sz += w * mz;
            ws += w;
        }
        sum = Vec3s(sx, sy, sz);
        wsum = ws;
    }
};

Vec3SGrid::Ptr bilateral(const Vec3SGrid& in, const FloatGrid* density, const SmoothOptions& o, const AxisKernel& ak)
{
    const AxisTaps at = axisTaps(ak, o.denseTaps);
    const std::array<int, 3> stride = at.stride, half = at.half;
    std::array<std::vector<float>, 3> ws;
    for (int a = 0; a < 3; ++a) ws[size_t(a)] = gaussianTaps(at.sigma[size_t(a)], half[size_t(a)]);
    const int taps = (2 * half[0] + 1) * (2 * half[1] + 1) * (2 * half[2] + 1);
    const RangeTable rangeLut(o.rangeSigma);
    const bool joint = density && o.densitySigma > 0.0;
    const float invTwoDs2 = joint ? float(1.0 / (2.0 * o.densitySigma * o.densitySigma)) : 0.0f;
    auto out = emptyLike(in);
    tree::LeafManager<Vec3STree> leaves(out->tree());
    leaves.foreach([&](Vec3STree::LeafNodeType& leaf, size_t) {
        auto acc = in.getConstAccessor();
        std::optional<FloatGrid::ConstAccessor> dacc;
        if (joint) dacc.emplace(density->getConstAccessor());
        thread_local Neighbourhood nb;
        nb.stride = stride;
        nb.half = half;
        nb.gather(leaf.origin(), acc, dacc ? &*dacc : nullptr);
        thread_local std::vector<long> tapOffset;
        thread_local std::vector<float> tapWeight;
        tapOffset.resize(size_t(taps));
        tapWeight.resize(size_t(taps));
        for (int dz = -half[2], t = 0; dz <= half[2]; ++dz)
            for (int dy = -half[1]; dy <= half[1]; ++dy)
                for (int dx = -half[0]; dx <= half[0]; ++dx, ++t) {
                    tapOffset[size_t(t)] = nb.offset(dx, dy, dz);
                    tapWeight[size_t(t)] = ws[2][size_t(dz + half[2])] * ws[1][size_t(dy + half[1])] * ws[0][size_t(dx + half[0])];
                }
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const Coord l = it.getCoord() - leaf.origin();
            const size_t ci = nb.at(nb.index(0, l[0], 0), nb.index(1, l[1], 0), nb.index(2, l[2], 0));
            const Vec3s n(nb.nx[ci], nb.ny[ci], nb.nz[ci]);
            // a zero normal has no direction: it takes the spatial mean of its non-zero neighbours
            const bool hasN = !(n == Vec3s(0.0f));
            const Kernel k{nb, ci, n, tapOffset.data(), tapWeight.data(), taps, rangeLut, invTwoDs2};
            Vec3s sum;
            float wsum;
            if (hasN && !joint) k.accumulate<true, false>(sum, wsum); // the common case
            else if (hasN) k.accumulate<true, true>(sum, wsum);
            else if (!joint) k.accumulate<false, false>(sum, wsum);
            else k.accumulate<false, true>(sum, wsum);
            it.setValue(finish(sum, wsum, n));
        }
    });
    return out;
}

} // namespace

Vec3SGrid::Ptr smoothLevel(const Vec3SGrid& in, const FloatGrid* density, const SmoothOptions& o, const AxisKernel& k)
{
    if (o.filter == Filter::Bilateral) return bilateral(in, density, o, k);
    // per axis: the cascade's taps (axisTaps), or (gaussian-direct) every voxel out to 3 sigma,
    // bounded by the active box (no active neighbour lies beyond it) and in double first, so a
    // sigma far beyond any grid cannot overflow the int
    const bool direct = o.filter == Filter::GaussianDirect;
    const AxisTaps t = axisTaps(k, o.denseTaps);
    const CoordBBox box = direct ? in.evalActiveVoxelBoundingBox() : CoordBBox();
    auto pass = [&](const Vec3SGrid& g, int a) {
        if (!direct) return gaussianPass(g, a, t.stride[size_t(a)], gaussianTaps(t.sigma[size_t(a)], t.half[size_t(a)]));
        const double sigma = k.sigma[a] * k.stride[a];
        const int R = int(std::clamp(std::ceil(3.0 * sigma), 1.0, double(std::clamp(box.dim()[a], 1, 1 << 24))));
        return gaussianPass(g, a, 1, gaussianTaps(sigma, R));
    };
    auto x = pass(in, 0);
    auto y = pass(*x, 1);
    x.reset();
    auto z = pass(*y, 2);
    // renormalize, with the fallback to the input normal where the mean cancelled
    renormalize(*z, &in);
    return z;
}

std::vector<Vec3SGrid::Ptr> buildLevels(Vec3SGrid::Ptr level0, const FloatGrid* density, const SmoothOptions& o,
                                        const std::function<void()>& onLevel)
{
    o.validate();
    if (!(o.scale > 0.0)) throw Error("buildLevels: the smoothing scale is not resolved");
    const Vec3d spacing = level0->voxelSize();
    std::vector<Vec3SGrid::Ptr> levels{level0};
    level0->setName("normal_level_0");
    for (int i = 0; i + 1 < o.levels; ++i) {
        auto next = smoothLevel(*levels.back(), density, o, levelKernel(o.scale, i, spacing));
        next->setName("normal_level_" + std::to_string(i + 1));
        levels.push_back(next);
        if (onLevel) onLevel();
    }
    return levels;
}

} // namespace exshade::stack
