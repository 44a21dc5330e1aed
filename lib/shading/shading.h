// exshade/shading/shading.h — the shading models (DESIGN.md, "Shading").
// Contract: pure functions of unit-or-zero normals and a unit light, in any one coordinate space
// (the renderer uses world space, the light rotated there from camera space once per frame).
// Every result is finite and lies in [0, 1] for any input, degenerate ones included:
//   - a zero normal ("no direction": a plateau, a cancelled level) contributes n.l = 0;
//   - the projected light l_{i+1} = l - n_{i+1} (n_{i+1}.l) is NOT renormalized (as in
//     Rusinkiewicz et al. 2006, eq. 4), so when n_{i+1} is parallel to l it shrinks to zero and
//     the scale term fades out smoothly instead of dividing by zero;
//   - on a plane (n_i = n_{i+1}) every scale term is exactly zero, and only the base coat shades.
// Header-only and branch-light: it runs per sample in the renderer's inner loop.
#pragma once
#include <glm/glm.hpp>
#include <algorithm>
#include <array>
#include <string>

namespace exshade::shading {

enum class Model { None, Lit, Toon, Exaggerated };
Model parseModel(const std::string& name); ///< none|lit|toon|exaggerated; UsageError
std::string modelName(Model m);

inline constexpr int kMaxLevels = 8;

struct Params {
    float exaggeration = 8.0f;   ///< a: the soft-toon gain (paper: 2..8; 8 chosen on Colin27, docs/SHADING.md)
    float ambient = 0.1f;        ///< the shade never falls below this
    float baseWeight = 1.0f;     ///< k_b, weight of the base coat (coarsest level, global light)
    /// k_i for the scale terms (pairs i, i+1), i = 0 .. levels-2.
    std::array<float, kMaxLevels> weights{1, 1, 1, 1, 1, 1, 1, 1};
    int levels = 0;              ///< normal levels in use (1..8; the renderer reads 0 as all the stack holds)
};

inline float clamp1(float x) { return std::clamp(x, -1.0f, 1.0f); }

/// Eq. 1: 1/2 + 1/2 n.l, lifted by the ambient term.
inline float lit(const glm::vec3& n, const glm::vec3& l, const Params& p)
{
    const float s = 0.5f + 0.5f * glm::dot(n, l);
    return p.ambient + (1.0f - p.ambient) * s;
}

/// Eq. 2: 1/2 + 1/2 clamp(a n.l).
inline float toon(const glm::vec3& n, const glm::vec3& l, const Params& p)
{
    const float s = 0.5f + 0.5f * clamp1(p.exaggeration * glm::dot(n, l));
    return p.ambient + (1.0f - p.ambient) * s;
}

/// One scale term (eq. 3-4): clamp(a n_i . l_{i+1}), l_{i+1} = l - n_{i+1}(n_{i+1}.l).
inline float scaleTerm(const glm::vec3& ni, const glm::vec3& ni1, const glm::vec3& l, float a)
{
    const glm::vec3 li1 = l - ni1 * glm::dot(ni1, l);
    return clamp1(a * glm::dot(ni, li1));
}

/// Exaggerated shading: 1/2 + 1/2 (sum_i k_i c_i + k_b c_b) / (sum_i k_i + k_b), with the base
/// coat c_b = clamp(a n_b . l) from the coarsest level, lifted by the ambient term.
inline float exaggerated(const glm::vec3* n, const glm::vec3& l, const Params& p)
{
    float sum = 0.0f, wsum = 0.0f;
    for (int i = 0; i + 1 < p.levels; ++i) {
        sum += p.weights[i] * scaleTerm(n[i], n[i + 1], l, p.exaggeration);
        wsum += p.weights[i];
    }
    sum += p.baseWeight * clamp1(p.exaggeration * glm::dot(n[p.levels - 1], l));
    wsum += p.baseWeight;
    const float s = 0.5f + 0.5f * (wsum > 0.0f ? sum / wsum : 0.0f);
    return p.ambient + (1.0f - p.ambient) * std::clamp(s, 0.0f, 1.0f);
}

} // namespace exshade::shading
