// exshade/render/shaders.h — the per-sample shaders, one type per shading model.
// Contract: a shader has one instance per thread (it owns its accessors) and is fixed for the
// frame (FrameContext); beginRay() is called per pixel, and operator() returns the shade of a
// sample at lattice point p (its cell and fractions, render/lattice.h), at distance t along the
// ray, with the normal for the N layer in n0 and, for term layers, the exaggerated terms in
// `terms`; a shader with kBatch > 1 (exaggerated) is also fed samples by push() and shades them
// kBatch at a time by run(), with the bits of operator(). Being types, not a switch, they
// let the integrator (render/integrator.h) carry no branch on the model in its loop. Shading
// normals are the negated normalized gradients (density grows inward), in world space.
#pragma once
#include "render/lattice.h"
#include "render/normal_pack.h"
#include "render/renderer.h"
#include "render/sampler.h"
#include "common/lanes.h"
#include "shading/shading.h"
#include <openvdb/openvdb.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace exshade::render::detail {

using namespace openvdb;

EXSHADE_ALWAYS_INLINE glm::vec3 shadingNormal(const Vec3s& g) // per shaded sample and level: inlined
{
    const float len2 = g.lengthSqr();
    if (!(len2 > 1e-12f)) return glm::vec3(0.0f);
    const float inv = -1.0f / std::sqrt(len2);
    return glm::vec3(g[0] * inv, g[1] * inv, g[2] * inv);
}

/// shadingNormal of the L levels of 4 gradient records at once: n[i] lane j is level i of
/// records[j], with shadingNormal's operations in the same order (common/lanes.h: each lane gets
/// shadingNormal's bits).
template<int L>
EXSHADE_ALWAYS_INLINE void shadingNormals4(const Vec3s* const records[4], lanes::F4 (*n)[3])
{
    using lanes::F4;
    for (int i = 0; i < L; ++i) {
        F4 g[3];
        for (int a = 0; a < 3; ++a) g[a] = F4{records[0][i][a], records[1][i][a], records[2][i][a], records[3][i][a]};
        const F4 len2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
        const lanes::I4 some = len2 > lanes::splat(1e-12f);
        const F4 inv = lanes::splat(-1.0f) / lanes::sqrt(len2);
        for (int a = 0; a < 3; ++a) n[i][a] = lanes::select(some, g[a] * inv, lanes::splat(0.0f));
    }
}

/// Where the marcher found a sample: the DensityBricks brick of the walk's leaf (-1: none),
/// that leaf's origin, and the sample's cell's offset in that brick (DensityBricks::offset) when
/// the marcher knows it (the walk's cell lies in its leaf), else -1. Without the offset the
/// brick is a hint: shaders check that the sample's cell lies in that leaf.
struct SampleSite {
    int32_t brick = -1;
    Coord origin;
    int32_t offset = -1;
};

/// What every shader of one frame reads: fixed for the frame.
struct FrameContext {
    const Scene& scene;
    const RenderOptions& options;
    shading::Params params; ///< with the level count resolved
    glm::vec3 light;        ///< world space, unit
};

/// The shaders, one type per model, so the marcher's inner loop has no branch on the model.
/// Each has one instance per thread (it owns accessors); beginRay() is called per pixel, and
/// operator() returns the shade of a sample at lattice point p, at distance t along the
/// ray, with the normal for the N layer in n0 and, for layers, the terms in `terms`.
struct ShadeNone {
    static constexpr bool kNormals = false;
    static constexpr int kBatch = 1;
    explicit ShadeNone(const FrameContext&) {}
    int termCount() const { return 0; }
    void beginRay(const Vec3d&, const Vec3d&) {}
    float operator()(const LatticePoint&, double, const SampleSite&, glm::vec3& n0, float*)
    {
        n0 = glm::vec3(0.0f);
        return 1.0f;
    }
};

/// The scene's normal pack, checked to hold `count` levels beginning with stack level `first`
/// (render() checks the same before it builds a shader; this keeps a shader from ever reading a
/// pack that is not there).
inline const NormalPack& packHolding(const FrameContext& f, int first, int count)
{
    const NormalPack& pack = f.scene.normals();
    if (!pack.index || pack.levels < count || pack.firstLevel != first)
        throw std::logic_error("shader: the scene's normal pack does not hold the levels it shades with");
    return pack;
}

/// Lit or toon shading with one level, read from the scene's normal pack, whose records must
/// begin with that level (render() checks: a scene built for lit or toon packs it; one built for
/// exaggerated shading holds level 0 first).
template<bool Toon>
struct ShadeOneLevel {
    static constexpr bool kNormals = true;
    static constexpr int kBatch = 1; // batched like exaggerated shading, it measured 1.04x slower
    PackedTrilinear packed;
    shading::Params params;
    glm::vec3 light;
    explicit ShadeOneLevel(const FrameContext& f)
        : packed(packHolding(f, f.options.level, 1)), params(f.params), light(f.light) {}
    int termCount() const { return 0; }
    void beginRay(const Vec3d&, const Vec3d&) {}
    float operator()(const LatticePoint& p, double, const SampleSite& site, glm::vec3& n0, float*)
    {
        Vec3s g;
        packed.levels<1>(p.cell, p.u, p.v, p.w, &g, site.brick, site.origin, site.offset);
        n0 = shadingNormal(g);
        return Toon ? shading::toon(n0, light, params) : shading::lit(n0, light, params);
    }
};

/// Exaggerated shading of L levels (a compile-time count: the per-level loops unroll).
template<int L>
struct ShadeExaggerated {
    static_assert(L >= 1 && L <= shading::kMaxLevels, "1 to 8 levels");
    static constexpr bool kNormals = true;
    static constexpr int kBatch = 4; ///< the integrator shades 4 samples at once (push, run)
    PackedTrilinear packed;
    shading::Params params;
    glm::vec3 light;
    shading::Combination comb;
    bool focus;
    Vec3d focusPoint, origin, dir;
    double invTwoR2 = 0.0;
    explicit ShadeExaggerated(const FrameContext& f)
        : packed(packHolding(f, 0, L)), params(f.params), light(f.light), comb(shading::combination(f.params)),
          focus(bool(f.options.focus))
    {
        if (params.levels != L) throw std::logic_error("ShadeExaggerated: level count mismatch");
        if (focus) {
            focusPoint = Vec3d(f.options.focus->x, f.options.focus->y, f.options.focus->z);
            const double r = f.options.focusRadiusFor(f.scene);
            invTwoR2 = 1.0 / (2.0 * r * r);
        }
    }
    int termCount() const { return L; }
    void beginRay(const Vec3d& o, const Vec3d& d) { origin = o; dir = d; }
    float operator()(const LatticePoint& p, double t, const SampleSite& site, glm::vec3& n0, float* terms)
    {
        Vec3s g[L];
        packed.levels<L>(p.cell, p.u, p.v, p.w, g, site.brick, site.origin, site.offset);
        return fromGradients(g, t, n0, terms);
    }
    /// The shade of a sample at distance t whose L blended gradients are g (the part of
    /// operator() after the normal pack's blend; a benchmark feeds it gradients blended otherwise).
    EXSHADE_ALWAYS_INLINE float fromGradients(const Vec3s* g, double t, glm::vec3& n0, float* terms) const
    {
        glm::vec3 n[L];
        for (int i = 0; i < L; ++i) n[i] = shadingNormal(g[i]);
        n0 = n[0];
        shading::exaggeratedTerms(n, light, params, terms, L);
        float f = 1.0f, detail;
        if (focus) f = float(std::exp(-(origin + t * dir - focusPoint).lengthSqr() * invTwoR2));
        const float s = lanes::clamp(shading::combineTerms<float>(terms, comb, L, f, detail), comb.lo, comb.hi);
        if (focus) // the layers hold the scale terms after the point of interest's falloff
            for (int i = 0; i + 1 < L; ++i) terms[i] *= f;
        return s;
    }

    /// Batched shading, the integrator's path: push() blends a sample's L gradients into the next
    /// of kBatch lanes (and its focus falloff), run() shades the lanes pushed at once, with
    /// fromGradients' operations in the same order in 4-float lanes (common/lanes.h: the same
    /// bits), and empties the batch.
    EXSHADE_ALWAYS_INLINE int push(const LatticePoint& p, double t, const SampleSite& site)
    {
        const int j = mCount++;
        packed.levels<L>(p.cell, p.u, p.v, p.w, mG[j], site.brick, site.origin, site.offset);
        if (focus) mF[j] = float(std::exp(-(origin + t * dir - focusPoint).lengthSqr() * invTwoR2));
        return j;
    }
    int pending() const { return mCount; }
    /// For each lane j < pending(): its shade s[j], with n0 its normal n0[j] and, with `terms`,
    /// its terms terms[i][j].
    void run(float* s, glm::vec3* n0, float (*terms)[kBatch])
    {
        using lanes::F4;
        using lanes::splat;
        for (int j = mCount; j < kBatch; ++j) // idle lanes: zero gradients, zero normals, unused
            for (int i = 0; i < L; ++i) mG[j][i] = Vec3s(0.0f);
        const Vec3s* const lanesG[kBatch] = {mG[0], mG[1], mG[2], mG[3]};
        F4 n[L][3];
        shadingNormals4<L>(lanesG, n);
        F4 c[L];
        shading::exaggeratedTermsOf<lanes::F4>(n, light, params, c, L);
        const F4 f = focus ? F4{mF[0], mF[1], mF[2], mF[3]} : splat(1.0f);
        F4 detail;
        const F4 shade = lanes::clamp(shading::combineTerms<F4>(c, comb, L, f, detail), splat(comb.lo), splat(comb.hi));
        if (focus && terms)
            for (int i = 0; i + 1 < L; ++i) c[i] *= f;
        for (int j = 0; j < mCount; ++j) {
            s[j] = shade[j];
            if (n0) n0[j] = glm::vec3(n[0][0][j], n[0][1][j], n[0][2][j]);
            if (terms)
                for (int i = 0; i < L; ++i) terms[i][j] = c[i][j];
        }
        mCount = 0;
    }

private:
    Vec3s mG[kBatch][L];
    float mF[kBatch] = {1.0f, 1.0f, 1.0f, 1.0f};
    int mCount = 0;
};

} // namespace exshade::render::detail
