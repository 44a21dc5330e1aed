// exshade/render/integrate/ray_sums.h — one ray's front-to-back sums, for the planes a frame writes.
// Contract: a shader of one lane is called as each sample is met (addOne); for a batched shader,
// add() composites a sample of opacity weight w = (1 - A) alpha and colour c at once (the opacity
// never depends on the shade) and holds its colour weights in the shader's lane j until flush()
// has the batch shaded; flush() adds the lanes' shaded colours (and term layers, and normals) in
// sample order. Both add w c_ch s, w c_ch term_i and w n in the same order, so every sum is the
// one a shader of one lane makes. Layers: the
// albedo and the exaggerated terms are summed; Aux: the depth and N sums (a plane beyond the
// colour was asked for). write() stores the sums in the image's planes at pixel pi.
#pragma once
#include "common/inline.h"
#include "image/image.h"
#include "render/march/lattice.h"
#include "shading/shading.h"
#include <glm/glm.hpp>
#include <cmath>
#include <cstddef>

namespace exshade::render::detail {

/// A pixel's depth from its sums: the opacity-weighted distance over the weight (0 when none).
inline float endDepth(float sDepth, float weight) { return weight > 0.0f ? sDepth / weight : 0.0f; }
/// A pixel's normal from its opacity-weighted sum n: n normalized into out, when it is not about
/// zero (else out is left as it is: a cleared plane's zero).
inline void endNormal(const float n[3], float* out)
{
    const float nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (nl > 1e-6f)
        for (int a = 0; a < 3; ++a) out[a] = n[a] / nl;
}

template<int B, bool Layers, bool Aux>
struct RaySums {
    float C[3] = {0, 0, 0}, A = 0.0f, wDepth = 0.0f, sDepth = 0.0f;
    float alb[3] = {0, 0, 0}, lay[Layers ? shading::kMaxLevels : 1][3] = {};
    glm::vec3 sNormal{0.0f};
    float bw[B], bwc[B][3]; ///< the pending lanes' opacity weights and colour weights

    /// The opacity and depth sums of a sample of weight w at distance t.
    EXSHADE_ALWAYS_INLINE void composite(float w, double t)
    {
        A += w;
        if (Aux) {
            sDepth += w * float(t);
            wDepth += w;
        }
    }

    /// A sample of weight w and transfer colour c (c[3] its opacity) at point p, distance t,
    /// shaded at once by a shader of one lane.
    template<class S, class Site>
    EXSHADE_ALWAYS_INLINE void addOne(S& shade, const LatticePoint& p, double t, const Site& site, float w, const float* c)
    {
        glm::vec3 n0;
        float terms[shading::kMaxLevels]; // a model with terms writes them all, layers or not
        const float s = shade.shadeOne(p, t, site, n0, terms);
        const float wc[3] = {w * c[0], w * c[1], w * c[2]};
        for (int ch = 0; ch < 3; ++ch) C[ch] += wc[ch] * s;
        if (Layers) {
            for (int ch = 0; ch < 3; ++ch) alb[ch] += wc[ch];
            for (int i = 0; i < shade.termCount(); ++i)
                for (int ch = 0; ch < 3; ++ch) lay[i][ch] += wc[ch] * terms[i];
        }
        if (Aux && S::kNormals) sNormal += w * n0;
        composite(w, t);
    }

    /// Holds the sample in a batched shader's lane j: weight w, transfer colour c.
    EXSHADE_ALWAYS_INLINE void add(int j, float w, const float* c, double t)
    {
        bw[j] = w;
        for (int ch = 0; ch < 3; ++ch) bwc[j][ch] = w * c[ch];
        composite(w, t);
    }

    /// Has `shade` shade its pending lanes and adds their colours, terms and normals in order.
    template<class S>
    EXSHADE_ALWAYS_INLINE void flush(S& shade, int nterms)
    {
        float s[B], tb[shading::kMaxLevels][B];
        glm::vec3 nb[B];
        const int n = shade.pending();
        shade.run(s, Aux && S::kNormals ? nb : nullptr, Layers ? tb : nullptr);
        for (int j = 0; j < n; ++j) {
            for (int ch = 0; ch < 3; ++ch) C[ch] += bwc[j][ch] * s[j];
            if (Layers) {
                for (int ch = 0; ch < 3; ++ch) alb[ch] += bwc[j][ch];
                for (int i = 0; i < nterms; ++i)
                    for (int ch = 0; ch < 3; ++ch) lay[i][ch] += bwc[j][ch] * tb[i][j];
            }
            if (Aux && S::kNormals) sNormal += bw[j] * nb[j];
        }
    }

    /// The sums into pixel pi of img (plane is W*H*3, a term layer's size); `raw`: the depth and
    /// normal sums as they are (RenderOptions::sums), else the depth divided by the opacity and the
    /// normal normalized.
    void write(image::Image& img, size_t pi, size_t plane, int nterms, bool raw) const
    {
        img.rgba[pi * 4 + 0] = C[0];
        img.rgba[pi * 4 + 1] = C[1];
        img.rgba[pi * 4 + 2] = C[2];
        img.rgba[pi * 4 + 3] = A;
        if (Aux && raw) {
            if (!img.depth.empty()) img.depth[pi] = sDepth;
            if (!img.normal.empty())
                for (int a = 0; a < 3; ++a) img.normal[pi * 3 + a] = sNormal[a];
        }
        if (Aux && !raw && !img.depth.empty()) img.depth[pi] = endDepth(sDepth, wDepth);
        if (Aux && !raw && !img.normal.empty()) {
            const float n[3] = {sNormal.x, sNormal.y, sNormal.z};
            endNormal(n, &img.normal[pi * 3]);
        }
        if (Layers) {
            for (int ch = 0; ch < 3; ++ch) img.albedo[pi * 3 + ch] = alb[ch];
            for (int j = 0; j < nterms; ++j)
                for (int ch = 0; ch < 3; ++ch) img.terms[size_t(j) * plane + pi * 3 + ch] = lay[j][ch];
        }
    }
};

} // namespace exshade::render::detail
