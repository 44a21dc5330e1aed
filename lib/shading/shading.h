// exshade/shading/shading.h — the shading models (docs/METHOD.md, section "Shading").
// Contract: pure functions of unit-or-zero normals and a unit light, in any one coordinate space
// (the renderer uses world space, the light rotated there from camera space once per frame).
// Every result is finite and lies in [ambient, 1] for any input, degenerate ones included:
//   - a zero normal ("no direction": a plateau, a cancelled level) contributes n.l = 0;
//   - the projected light l_{i+1} = l - n_{i+1} (n_{i+1}.l) (eq. 4) is used as it is by default
//     (Rusinkiewicz et al. 2006: the scale term fades out smoothly where n_{i+1} is parallel to
//     l); with `normalizeLight` it is rescaled to unit length (the hat of Joshi & Rheingans'
//     eq. 3: detail shows also where a surface faces the light), and below a length of 1e-3 it
//     is taken as zero (no NaN);
//   - on a plane (n_i = n_{i+1}) every scale term is exactly zero, and only the base coat shades.
// The exaggerated shade combines a base shade b (the base coat, lit's cosine by default) with the
// scale terms' weighted mean x (combineTerms): by default x is added and bent smoothly toward the
// bounds where it would leave [ambient, 1] (Combine::Soft: nothing clips); Combine::Clamp and
// Combine::Normalize add it, clamped or scaled down. With Normalize the shade is exactly affine in
// the terms: the renderer's term layers rebuild it with any weights.
// Header-only and branch-light: it runs per sample in the renderer's inner loop.
#pragma once
#include "common/inline.h"
#include "common/lanes.h"
#include <glm/glm.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace exshade::shading {

enum class Model { None, Lit, Toon, Exaggerated };
Model parseModel(const std::string& name); ///< none|lit|toon|exaggerated; UsageError
std::string modelName(Model m);
std::string modelNames(); ///< "none|lit|toon|exaggerated", for --help

inline constexpr int kMaxLevels = 8;

/// How the scale terms' weighted detail x joins the base shade b (combineTerms):
/// Soft: s = b + x r / sqrt(r^2 + x^2), r the room left (1 - b for x > 0, else b - ambient): x is
///   added as Clamp adds it where it is small against the room, and bent smoothly toward the
///   bound where it is not, so nothing clips and a light-facing surface still shows dark detail,
///   a turned-away one light detail;
/// Clamp: s = clamp(b + x) (the sum clipped to [ambient, 1]);
/// Normalize: s = b + x with both divided by k_b + g (never clips; exactly affine in the terms:
///   Rusinkiewicz et al.'s weighted mean of the terms).
enum class Combine { Soft, Clamp, Normalize };
Combine parseCombine(const std::string& name); ///< soft|clamp|normalize; UsageError
std::string combineName(Combine c);
std::string combineNames(); ///< "soft|clamp|normalize", for --help

/// How the scale-term weights k_i follow the levels' smoothing scales sigma_{i+1}:
/// k_i = (sigma_{i+1} / sigma_coarsest)^p, p = 0, 1, -1, -2.
enum class WeightScheme { Constant, Sigma, InvSigma, InvSigma2 };
/// The default scheme (docs/LOOK.md): the renderer's tools derive Params::weights from it.
inline constexpr WeightScheme kDefaultWeightScheme = WeightScheme::Constant;
WeightScheme parseWeightScheme(const std::string& name); ///< constant|sigma|inv-sigma|inv-sigma2; UsageError
std::string weightSchemeName(WeightScheme s);
std::string weightSchemeNames(); ///< "constant|sigma|inv-sigma|inv-sigma2", for --help
/// The weights k_0 .. k_{levels-2} for levels whose spatial sigmas (any one unit; sigma[0] of
/// level 0 is ignored) are given. Unit-free: scaled by the coarsest level's sigma.
std::array<float, kMaxLevels> schemeWeights(WeightScheme s, const std::vector<double>& levelSigmas, int levels);

struct Params {
    // The defaults were chosen by measurement on 39 views of ten volumes and the sphere
    // (docs/LOOK.md): the effective shade's black and white fractions, its large-scale
    // correlation with lit's, detail and grain.
    float exaggeration = 4.0f;   ///< a: the soft-toon gain of the scale terms and toon shading
    float baseExaggeration = 1.0f; ///< a_b: the gain of the base coat (1: a cosine, lit-like form)
    float ambient = 0.0f;        ///< the shade never falls below this
    float baseWeight = 1.0f;     ///< k_b: the base coat's weight against the detail's g (soft: the detail is g / k_b)
    /// k_i for the scale terms (pairs i, i+1), i = 0 .. levels-2.
    std::array<float, kMaxLevels> weights{1, 1, 1, 1, 1, 1, 1, 1};
    float detailGain = 3.0f;     ///< g: the weight of the scale terms' weighted mean against the base coat's (see combination())
    bool normalizeLight = false; ///< rescale l_{i+1} to unit length (eq. 3's hat); off: eq. 4 as it is
    Combine combine = Combine::Soft; ///< how detail joins the base coat (see Combine)
    int levels = 0;              ///< normal levels in use (1..8; the renderer reads 0 as all the stack holds)
    void validate() const;       ///< UsageError on a value out of range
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
inline float scaleTerm(const glm::vec3& ni, const glm::vec3& ni1, const glm::vec3& l, float a, bool normalizeLight = false)
{
    glm::vec3 li1 = l - ni1 * glm::dot(ni1, l);
    if (normalizeLight) {
        const float len = glm::length(li1);
        li1 = len > 1e-3f ? li1 / len : glm::vec3(0.0f);
    }
    return clamp1(a * glm::dot(ni, li1));
}

/// The base coat c_b = clamp(a_b n_b . l), n_b the coarsest level in use, the global light.
inline float baseTerm(const glm::vec3& nb, const glm::vec3& l, const Params& p)
{
    return clamp1(p.baseExaggeration * glm::dot(nb, l));
}

/// The terms of exaggerated shading from normals given by axis, n[i][a] axis a of level i's normal
/// (unit or zero), for T = float (one sample) or lanes::F4 (4 samples, one a lane: one body, so
/// each lane computes the one-sample bits): c[i] = scale term i (i < levels - 1), c[levels - 1] =
/// the base coat. The same values as scaleTerm and baseTerm (up to rounding), from the dot
/// products d_i = n_i.l and e_i = n_i.n_{i+1} alone: n_i.l_{i+1} = d_i - e_i d_{i+1}, and for the
/// unit light and a unit or zero n_{i+1}, |l_{i+1}|^2 = 1 - d_{i+1}^2. It runs per shaded sample,
/// so it is inlined into the shader's loop.
template<class T>
EXSHADE_ALWAYS_INLINE void exaggeratedTermsOf(const T (*n)[3], const glm::vec3& l, const Params& p, T* c, int levels)
{
    using lanes::splatAs;
    if (levels < 1) return; // no term (a caller's count known at compile time drops the test)
    // read once: c may alias p as far as the compiler knows, which would reload them per term
    const T a = splatAs(p.exaggeration, T()), ab = splatAs(p.baseExaggeration, T());
    const T lx = splatAs(l.x, T()), ly = splatAs(l.y, T()), lz = splatAs(l.z, T());
    const T one = splatAs(1.0f, T()), minusOne = splatAs(-1.0f, T());
    const bool normalizeLight = p.normalizeLight;
    T d[kMaxLevels];
    for (int i = 0; i < levels; ++i) d[i] = n[i][0] * lx + n[i][1] * ly + n[i][2] * lz;
    for (int i = 0; i + 1 < levels; ++i) {
        const T e = n[i][0] * n[i + 1][0] + n[i][1] * n[i + 1][1] + n[i][2] * n[i + 1][2];
        T x = d[i] - e * d[i + 1];
        if (normalizeLight) { // |l_{i+1}| > 1e-3, else l_{i+1} is taken as zero (scaleTerm)
            const T len2 = one - d[i + 1] * d[i + 1];
            x = lanes::select(len2 > splatAs(1e-6f, T()), x / lanes::sqrt(len2), splatAs(0.0f, T()));
        }
        c[i] = lanes::clamp(a * x, minusOne, one);
    }
    c[levels - 1] = lanes::clamp(ab * d[levels - 1], minusOne, one);
}

/// exaggeratedTermsOf for one sample's normals. `levels` (default p.levels) lets a caller with a
/// compile-time count have the loop unrolled.
EXSHADE_ALWAYS_INLINE void exaggeratedTerms(const glm::vec3* n, const glm::vec3& l, const Params& p, float* c, int levels)
{
    float na[kMaxLevels][3];
    for (int i = 0; i < levels; ++i) na[i][0] = n[i].x, na[i][1] = n[i].y, na[i][2] = n[i].z;
    exaggeratedTermsOf<float>(na, l, p, c, levels);
}

inline void exaggeratedTerms(const glm::vec3* n, const glm::vec3& l, const Params& p, float* c)
{
    exaggeratedTerms(n, l, p, c, p.levels);
}

/// The weights of a frame's combination (combineTerms), from the parameters (L = p.levels):
///   b = offset + coef[L-1] c_b, the base shade: ambient + (1 - ambient)(1/2 + 1/2 k c_b), with
///       k = 1 (Soft), k_b (Clamp) or k_b / (k_b + g) (Normalize);
///   x = sum_{i < L-1} coef[i] c_i, the detail: (1 - ambient)/2 times g sum_i k_i c_i / sum_i k_i,
///       over k_b (Soft), as it is (Clamp) or over k_b + g (Normalize).
/// So where nothing bends or clips, the shade's slope per unit n_i.l_{i+1} of term i is
/// (1 - ambient)/2 a g k_i / (k_b sum k) with Soft (docs/METHOD.md: each term's effective gain).
/// offset and coef are what exshade-render --layers writes as the term layers' weights.
struct Combination {
    Combine mode = Combine::Soft;
    float offset = 0.5f;
    float coef[kMaxLevels] = {};
    float lo = 0.0f, hi = 1.0f; ///< ambient, 1: the shade's range
};

inline Combination combination(const Params& p)
{
    Combination k;
    k.mode = p.combine;
    float ksum = 0.0f;
    for (int i = 0; i + 1 < p.levels; ++i) ksum += p.weights[i];
    const float g = ksum > 0.0f ? p.detailGain : 0.0f;
    const float half = 0.5f * (1.0f - p.ambient);
    float base = half, detail = half * g / p.baseWeight; // Soft: coef of c_b, and of the terms' weighted mean
    if (p.combine == Combine::Clamp) base = half * p.baseWeight, detail = half * g;
    if (p.combine == Combine::Normalize) base = half * p.baseWeight / (p.baseWeight + g), detail = half * g / (p.baseWeight + g);
    for (int i = 0; i + 1 < p.levels; ++i) k.coef[i] = ksum > 0.0f ? detail * p.weights[i] / ksum : 0.0f;
    if (p.levels > 0) k.coef[p.levels - 1] = base;
    k.offset = p.ambient + half;
    k.lo = p.ambient;
    k.hi = 1.0f;
    return k;
}

/// The combination of L = levels >= 1 terms c (exaggeratedTermsOf) with a point-of-interest falloff f
/// (1: none), for T = float or lanes::F4 (one body: each lane gets the scalar bits). Returns the
/// shade before the final clamp to [lo, hi] and, in `detail`, the scale terms' part of it, which
/// is linear in f (the falloff scales the detail after it is bent): the shade at falloff f' is
/// the returned value minus (1 - f'/f) detail.
///   Soft: b + f x r / sqrt(r^2 + x^2), r = hi - b where x > 0, else b - lo (in [lo, hi]);
///   Clamp, Normalize: b + f x.
template<class T>
EXSHADE_ALWAYS_INLINE T combineTerms(const T* c, const Combination& k, int levels, T f, T& detail)
{
    using lanes::splatAs;
    T x = splatAs(0.0f, T());
    for (int i = 0; i + 1 < levels; ++i) x += splatAs(k.coef[i], T()) * c[i];
    const T b = splatAs(k.offset, T()) + splatAs(k.coef[levels - 1], T()) * c[levels - 1];
    if (k.mode == Combine::Soft) {
        // r = 0 (b at its bound) bends every x to 0 there; the 1e-30 keeps 0/0 from x = r = 0
        const T r = lanes::select(x > splatAs(0.0f, T()), splatAs(k.hi, T()) - b, b - splatAs(k.lo, T()));
        detail = f * (x * r / (lanes::sqrt(r * r + x * x) + splatAs(1e-30f, T())));
    } else {
        detail = f * x;
    }
    return b + detail;
}

/// Exaggerated shading (Rusinkiewicz et al. 2006, eqs. 3-4 of Joshi & Rheingans) of normals by
/// axis n[i][a] (unit or zero), for T = float or lanes::F4: the terms into c (exaggeratedTermsOf),
/// combined by combineTerms with the falloff f and clamped to the shade's range. The one body of
/// the formula: the renderer's one-sample and 4-lane shaders and exaggerated() below all call it.
template<class T>
EXSHADE_ALWAYS_INLINE T exaggeratedShade(const T (*n)[3], const glm::vec3& l, const Params& p, const Combination& k,
                                         int levels, T f, T* c)
{
    exaggeratedTermsOf<T>(n, l, p, c, levels);
    T detail;
    return lanes::clamp(combineTerms<T>(c, k, levels, f, detail), lanes::splatAs(k.lo, T()), lanes::splatAs(k.hi, T()));
}

/// exaggeratedShade of one sample's normals, `detailScale` the point-of-interest falloff.
inline float exaggerated(const glm::vec3* n, const glm::vec3& l, const Params& p, float detailScale = 1.0f)
{
    if (p.levels < 1) return p.ambient + 0.5f * (1.0f - p.ambient);
    float na[kMaxLevels][3], c[kMaxLevels];
    for (int i = 0; i < p.levels; ++i) na[i][0] = n[i].x, na[i][1] = n[i].y, na[i][2] = n[i].z;
    return exaggeratedShade<float>(na, l, p, combination(p), p.levels, detailScale, c);
}

} // namespace exshade::shading
