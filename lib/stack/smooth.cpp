#include "stack/smooth.h"
#include "common/error.h"
#include "common/inline.h"
#include "common/names.h"
#include <openvdb/tree/LeafManager.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <cstdlib>
#include <cstring>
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

} // namespace

std::optional<std::array<int, 3>> stepReach(const SmoothOptions& o, const AxisKernel& k)
{
    if (o.filter == Filter::GaussianDirect) return std::nullopt;
    const AxisTaps t = axisTaps(k, o.denseTaps);
    return std::array<int, 3>{t.half[0] * t.stride[0], t.half[1] * t.stride[1], t.half[2] * t.stride[2]};
}

namespace {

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

/// Every value of `g` scaled to unit length, in place; where its length is below 1e-3 (the mean
/// cancelled), `fallback`'s value instead.
void renormalize(Vec3SGrid& g, const Vec3SGrid& fallback)
{
    tree::LeafManager<Vec3STree> leaves(g.tree());
    leaves.foreach([&](Vec3STree::LeafNodeType& leaf, size_t) {
        auto acc = fallback.getConstAccessor();
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const Vec3s v = *it;
            const float len = v.length();
            it.setValue(len > 1e-3f ? v / len : acc.getValue(it.getCoord()));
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

    Neighbourhood() = default;
    Neighbourhood(const std::array<int, 3>& s, const std::array<int, 3>& h) : stride(s), half(h)
    {
        for (int a = 0; a < 3; ++a) len[a] = stride[a] < 8 ? 8 + 2 * half[a] * stride[a] : 8 * (2 * half[a] + 1);
    }

    void gather(const Coord& origin, const Vec3SGrid::ConstAccessor& acc, const FloatGrid::ConstAccessor* dacc)
    {
        const size_t total = size_t(len[0]) * len[1] * len[2];
        nx.resize(total);
        ny.resize(total);
        nz.resize(total);
        if (dacc) rho.resize(total);
        // row by row along x; within a row, runs of consecutive coordinates (the whole row, or the
        // 8-voxel blocks of a wide stride) are copied leaf by leaf, with one accessor probe a
        // leaf; where no leaf holds a run's voxels (a tile or the background) each is probed
        auto put = [&](size_t i, const Coord& p, bool on, Vec3s m) {
            if (!on || m == Vec3s(0.0f)) on = false, m = Vec3s(0.0f);
            nx[i] = m[0];
            ny[i] = m[1];
            nz[i] = m[2];
            if (dacc) rho[i] = on ? dacc->getValue(p) : 0.0f;
        };
        const int run = stride[0] < 8 ? len[0] : 8;
        for (int z = 0; z < len[2]; ++z)
            for (int y = 0; y < len[1]; ++y) {
                const int gy = origin[1] + globalOffset(1, y), gz = origin[2] + globalOffset(2, z);
                const size_t row = at(0, y, z);
                for (int x0 = 0; x0 < len[0]; x0 += run) {
                    int x = x0;
                    while (x < x0 + run) {
                        const int gx = origin[0] + globalOffset(0, x);
                        const Coord p(gx, gy, gz);
                        const int n = std::min(x0 + run - x, 8 - (gx & 7)); // voxels left in this leaf
                        if (const auto* leaf = acc.probeConstLeaf(p)) {
                            for (int k = 0; k < n; ++k) {
                                const Coord q(gx + k, gy, gz);
                                const Index o = Vec3STree::LeafNodeType::coordToOffset(q);
                                put(row + size_t(x + k), q, leaf->isValueOn(o), leaf->getValue(o));
                            }
                        } else {
                            for (int k = 0; k < n; ++k) {
                                const Coord q(gx + k, gy, gz);
                                Vec3s m;
                                const bool on = acc.probeValue(q, m);
                                put(row + size_t(x + k), q, on, m);
                            }
                        }
                        x += n;
                    }
                }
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

/// A leaf's taps, the same for each of its voxels: buffer offsets and spatial weights; the range
/// weight's 1 / sigma_r^2 and the joint density weight's 1 / (2 sigma_d^2) (0: not joint).
struct RowTaps {
    const long* offset;
    const float* spatial;
    int taps;
    float invRs2, invTwoDs2;
};

// eight floats (or ints) as one value: GCC's and clang's vector extension; one register with AVX2,
// two without
// (the helpers are inlined into each build of the row kernel, so no vector crosses a call: GCC's
// note that such a call's ABI would differ without AVX does not apply)
#if defined(__clang__)
#pragma clang diagnostic ignored "-Wpsabi"
#elif defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
typedef float F8 __attribute__((vector_size(32)));
typedef int32_t I8 __attribute__((vector_size(32)));

EXSHADE_ALWAYS_INLINE F8 load8(const float* p)
{
    F8 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
EXSHADE_ALWAYS_INLINE F8 splat8(float x) { return F8{x, x, x, x, x, x, x, x}; }
EXSHADE_ALWAYS_INLINE F8 select8(I8 mask, F8 a) { return (F8)((I8)a & mask); } ///< a where mask, else 0

/// exp(x) for x <= 0 as (1 + x/1024)^1024, x clamped to -80: ten multiplies, a relative error below
/// x^2 / 2048 (0.8% at the range kernel's far end, exp(-4) at sigma_r = 0.5) and no denormal on
/// the way.
EXSHADE_ALWAYS_INLINE F8 expNonPositive(F8 x)
{
    const F8 lo = splat8(-80.0f);
    const I8 below = x < lo;
    x = (F8)(((I8)x & ~below) | ((I8)lo & below));
    F8 b = splat8(1.0f) + x * splat8(1.0f / 1024.0f);
    for (int i = 0; i < 10; ++i) b *= b; // ^1024
    return b;
}

/// One row of 8 voxels along x (contiguous in the buffer from ci0) through all taps at once, each
/// lane one voxel. A lane whose centre has a normal weights a tap by the range term
/// exp(-|n - n'|^2 / (2 sigma_r^2)) = exp((c - 1) / sigma_r^2) for unit normals, c = n.n', and
/// drops it when c <= 0 (facing away, or no normal); a lane without one (zero: no information)
/// takes the spatial mean of the taps that have a normal. Joint: times
/// exp(-(rho - rho')^2 / (2 sigma_d^2)). out: 8 sums x, y, z, then 8 weights.
template<bool Joint>
EXSHADE_ALWAYS_INLINE void rowBody(const Neighbourhood& nb, size_t ci0, const RowTaps& rt, float* out)
{
    const float *NX = nb.nx.data() + ci0, *NY = nb.ny.data() + ci0, *NZ = nb.nz.data() + ci0;
    const float* RH = Joint ? nb.rho.data() + ci0 : nullptr;
    const F8 zero = splat8(0.0f), one = splat8(1.0f), invRs2 = splat8(rt.invRs2), invTwoDs2 = splat8(rt.invTwoDs2);
    const F8 cx = load8(NX), cy = load8(NY), cz = load8(NZ);
    const I8 has = (cx != zero) | (cy != zero) | (cz != zero);
    const F8 r0 = Joint ? load8(RH) : zero;
    F8 sx = zero, sy = zero, sz = zero, ws = zero;
    for (int t = 0; t < rt.taps; ++t) {
        const long o = rt.offset[t];
        const F8 mx = load8(NX + o), my = load8(NY + o), mz = load8(NZ + o);
        const F8 c = mx * cx + my * cy + mz * cz;
        F8 arg = select8(has, (c - one) * invRs2);
        if (Joint) {
            const F8 dr = load8(RH + o) - r0;
            arg -= dr * dr * invTwoDs2;
        }
        const I8 facing = c > zero;
        const I8 present = (mx * mx + my * my + mz * mz) > zero;
        const I8 keep = (has & facing) | (~has & present);
        const F8 w = select8(keep, splat8(rt.spatial[t]) * expNonPositive(arg));
        sx += w * mx;
        sy += w * my;
        sz += w * mz;
        ws += w;
    }
    std::memcpy(out, &sx, sizeof sx);
    std::memcpy(out + 8, &sy, sizeof sy);
    std::memcpy(out + 16, &sz, sizeof sz);
    std::memcpy(out + 24, &ws, sizeof ws);
}

// the row kernel built twice, for AVX2 + FMA (one row is one register) and for the baseline,
// chosen once at run time
template<bool Joint>
__attribute__((target("avx2,fma"))) void rowAvx2(const Neighbourhood& nb, size_t ci0, const RowTaps& rt, float* out)
{
    rowBody<Joint>(nb, ci0, rt, out);
}
template<bool Joint>
void rowBaseline(const Neighbourhood& nb, size_t ci0, const RowTaps& rt, float* out)
{
    rowBody<Joint>(nb, ci0, rt, out);
}
/// Whether the AVX2 build runs: the CPU has AVX2 and FMA, and EXSHADE_NO_AVX2 is not set (so the
/// tests can run the baseline build on any machine; asked once per filter application).
bool useAvx2()
{
    if (const char* off = std::getenv("EXSHADE_NO_AVX2"); off && *off) return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

Vec3SGrid::Ptr bilateral(const Vec3SGrid& in, const FloatGrid* density, const SmoothOptions& o, const AxisKernel& ak)
{
    const AxisTaps at = axisTaps(ak, o.denseTaps);
    const std::array<int, 3> stride = at.stride, half = at.half;
    std::array<std::vector<float>, 3> ws;
    for (int a = 0; a < 3; ++a) ws[size_t(a)] = gaussianTaps(at.sigma[size_t(a)], half[size_t(a)]);
    const float invRs2 = float(1.0 / (o.rangeSigma * o.rangeSigma));
    const bool avx2 = useAvx2();
    const bool joint = density && o.densitySigma > 0.0;
    const float invTwoDs2 = joint ? float(1.0 / (2.0 * o.densitySigma * o.densitySigma)) : 0.0f;
    // the buffer's layout and so each tap's offset into it are the same for every leaf
    const Neighbourhood layout(stride, half);
    std::vector<long> tapOffset;
    std::vector<float> tapWeight;
    for (int dz = -half[2]; dz <= half[2]; ++dz)
        for (int dy = -half[1]; dy <= half[1]; ++dy)
            for (int dx = -half[0]; dx <= half[0]; ++dx) {
                tapOffset.push_back(layout.offset(dx, dy, dz));
                tapWeight.push_back(ws[2][size_t(dz + half[2])] * ws[1][size_t(dy + half[1])] * ws[0][size_t(dx + half[0])]);
            }
    const RowTaps rt{tapOffset.data(), tapWeight.data(), int(tapOffset.size()), invRs2, invTwoDs2};
    auto row = joint ? (avx2 ? rowAvx2<true> : rowBaseline<true>) : (avx2 ? rowAvx2<false> : rowBaseline<false>);
    auto out = emptyLike(in);
    tree::LeafManager<Vec3STree> leaves(out->tree());
    leaves.foreach([&](Vec3STree::LeafNodeType& leaf, size_t) {
        auto acc = in.getConstAccessor();
        std::optional<FloatGrid::ConstAccessor> dacc;
        if (joint) dacc.emplace(density->getConstAccessor());
        thread_local Neighbourhood nb;
        nb.stride = layout.stride; // the layout, with the buffers this thread already holds
        nb.half = layout.half;
        nb.len = layout.len;
        nb.gather(leaf.origin(), acc, dacc ? &*dacc : nullptr);
        const auto& mask = leaf.getValueMask();
        float sums[32];
        for (int z = 0; z < 8; ++z)
            for (int y = 0; y < 8; ++y) {
                bool any = false;
                for (int x = 0; x < 8 && !any; ++x) any = mask.isOn(unsigned(x << 6 | y << 3 | z));
                if (!any) continue;
                const size_t ci0 = nb.at(nb.index(0, 0, 0), nb.index(1, y, 0), nb.index(2, z, 0));
                row(nb, ci0, rt, sums);
                for (int x = 0; x < 8; ++x) {
                    const unsigned n = unsigned(x << 6 | y << 3 | z);
                    if (!mask.isOn(n)) continue;
                    const Vec3s centre(nb.nx[ci0 + x], nb.ny[ci0 + x], nb.nz[ci0 + x]);
                    leaf.setValueOnly(n, finish(Vec3s(sums[x], sums[8 + x], sums[16 + x]), sums[24 + x], centre));
                }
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
    renormalize(*z, in);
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
