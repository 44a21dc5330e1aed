// exshade/render/shade/exaggerated.h — exaggerated shading of L normal levels.
// Contract: a sample's L gradients are blended from the scene's normal pack (its records hold
// levels 0 .. L-1 per voxel), their normals shaded by shading::exaggeratedShade, the one body of
// the formula, with the point of interest's falloff. The integrator shades 4 samples at once
// (push, then run, in 4-float lanes); operator() shades one, with the same bits (each lane of the
// template body computes the one-sample operations in the same order). With term layers, the
// scale terms are returned after the falloff (the layers' contract, image/image.h).
#pragma once
#include "render/shade/context.h"
#include "render/shade/normals.h"
#include "render/shade/one_level.h"
#include <stdexcept>

namespace exshade::render::detail {

template<int L>
struct ShadeExaggerated {
    static_assert(L >= 1 && L <= shading::kMaxLevels, "1 to 8 levels");
    static constexpr bool kNormals = true;
    static constexpr int kBatch = 4; ///< the integrator shades 4 samples at once (push, run)
    PackedTrilinear packed;
    shading::Params params;
    glm::vec3 light;
    shading::Combination comb;
    Focus focus;
    openvdb::Vec3d origin, dir;
    explicit ShadeExaggerated(const FrameContext& f)
        : packed(packHolding(f, 0, L)), params(f.params), light(f.light), comb(shading::combination(f.params)), focus(f.focus)
    {
        if (params.levels != L) throw std::logic_error("ShadeExaggerated: level count mismatch");
    }
    int termCount() const { return L; }
    void beginRay(const openvdb::Vec3d& o, const openvdb::Vec3d& d) { origin = o; dir = d; }

    /// One sample's shade, its normal n0 and its terms.
    float operator()(const LatticePoint& p, double t, const SampleSite& site, glm::vec3& n0, float* terms)
    {
        openvdb::Vec3s g[L];
        packed.levels<L>(p.cell, p.u, p.v, p.w, g, site.brick, site.origin, site.offset);
        return fromGradients(g, t, n0, terms);
    }
    /// The shade of a sample at distance t whose L blended gradients are g (the part of
    /// operator() after the normal pack's blend; a benchmark feeds it gradients blended otherwise).
    EXSHADE_ALWAYS_INLINE float fromGradients(const openvdb::Vec3s* g, double t, glm::vec3& n0, float* terms) const
    {
        float n[L][3];
        for (int i = 0; i < L; ++i) {
            const glm::vec3 ni = shadingNormal(g[i]);
            n[i][0] = ni.x, n[i][1] = ni.y, n[i][2] = ni.z;
        }
        n0 = glm::vec3(n[0][0], n[0][1], n[0][2]);
        const float f = focus.on ? focus.at(origin, dir, t) : 1.0f;
        const float s = shading::exaggeratedShade<float>(n, light, params, comb, L, f, terms);
        if (focus.on) // the layers hold the scale terms after the point of interest's falloff
            for (int i = 0; i + 1 < L; ++i) terms[i] *= f;
        return s;
    }

    /// Blends a sample's L gradients into the next of kBatch lanes (and its falloff); returns its lane.
    EXSHADE_ALWAYS_INLINE int push(const LatticePoint& p, double t, const SampleSite& site)
    {
        const int j = mCount++;
        packed.levels<L>(p.cell, p.u, p.v, p.w, mG[j], site.brick, site.origin, site.offset);
        if (focus.on) mF[j] = focus.at(origin, dir, t);
        return j;
    }
    int pending() const { return mCount; }
    /// For each lane j < pending(): its shade s[j], with n0 its normal n0[j] and, with `terms`,
    /// its terms terms[i][j]; then the batch is empty.
    EXSHADE_ALWAYS_INLINE void run(float* s, glm::vec3* n0, float (*terms)[kBatch])
    {
        using lanes::F4;
        for (int j = mCount; j < kBatch; ++j) // idle lanes: zero gradients, zero normals, unused
            for (int i = 0; i < L; ++i) mG[j][i] = openvdb::Vec3s(0.0f);
        const openvdb::Vec3s* const lanesG[kBatch] = {mG[0], mG[1], mG[2], mG[3]};
        F4 n[L][3];
        shadingNormals4<L>(lanesG, n);
        const F4 f = focus.on ? F4{mF[0], mF[1], mF[2], mF[3]} : lanes::splat(1.0f);
        F4 c[L];
        const F4 shade = shading::exaggeratedShade<F4>(n, light, params, comb, L, f, c);
        if (focus.on && terms)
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
    openvdb::Vec3s mG[kBatch][L];
    float mF[kBatch] = {1.0f, 1.0f, 1.0f, 1.0f};
    int mCount = 0;
};

} // namespace exshade::render::detail
