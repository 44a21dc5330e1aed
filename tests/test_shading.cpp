// Shading models, term layers, the point of interest, the batched shader and the look statistics,
// through the renderer (the scalar formulas against the batched ones, layers against the image).
#include "common/error.h"
#include "common/progress.h"
#include "image/image_io.h"
#include "image/look.h"
#include "render/integrate/march_models.h"
#include "render/renderer.h"
#include "render/shade/exaggerated.h"
#include "shading/shading.h"
#include "stack/prepare.h"
#include "support/testing.h"
#include "support/render_helpers.h"
#include <gtest/gtest.h>
#include <Imath/half.h>
#include <OpenImageIO/imageio.h>
#include <openvdb/tools/Interpolation.h>
#include <tbb/task_arena.h>
#include <cmath>
#include <random>

using namespace exshade;
using namespace exshade::tst;

TEST(Shading, ScaleTermsVanishOnAPlaneButTheBaseCoatDoesNot)
{
    std::mt19937 rng(7);
    std::normal_distribution<float> g;
    for (const auto mode : {shading::Combine::Soft, shading::Combine::Clamp, shading::Combine::Normalize}) {
        shading::Params p;
        p.levels = 4;
        p.combine = mode;
        p.baseWeight = 1.5f;
        for (int trial = 0; trial < 1000; ++trial) {
            glm::vec3 n = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
            glm::vec3 l = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
            ASSERT_NEAR(shading::scaleTerm(n, n, l, p.exaggeration), 0.0f, 1e-5f);
            glm::vec3 ns[4] = {n, n, n, n};
            const float e = shading::exaggerated(ns, l, p);
            // only the base coat shades: clamp(a_b n.l), at its full weight (soft), weighted
            // k_b of k_b + g (normalized sum) or k_b (clamped sum)
            const float base = shading::clamp1(p.baseExaggeration * glm::dot(n, l));
            const float k = mode == shading::Combine::Soft        ? 1.0f
                            : mode == shading::Combine::Normalize ? p.baseWeight / (p.baseWeight + p.detailGain)
                                                                  : p.baseWeight;
            const float expect = std::clamp(p.ambient + (1 - p.ambient) * (0.5f + 0.5f * base * k), p.ambient, 1.0f);
            // (rounding in n.(l - n(n.l)) is ~1e-7, amplified by the gain a of the scale terms)
            ASSERT_NEAR(e, expect, 2e-4f) << shading::combineName(mode);
            if (std::fabs(glm::dot(n, l)) > 0.2f) { // the base coat moves the shade off mid-grey
                ASSERT_GT(std::fabs(e - (p.ambient + (1 - p.ambient) * 0.5f)), 0.09f * k * (1 - p.ambient));
            }
        }
    }
}

TEST(Shading, SoftDetailNeverLeavesTheRangeAndIsTheClampedSumWhereThatDoesNotClip)
{
    // the default combination: at any terms, gains and weights the shade lies in [ambient, 1]
    // before any clamp; small detail is added as the clamped sum adds it (slope 1); a base shade
    // at white still shows dark detail, at the ambient floor light detail; and the detail's part
    // is linear in the falloff (the point of interest's contract)
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int darkOnWhite = 0, lightOnBlack = 0, small = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        shading::Params p;
        p.levels = 2 + trial % 7;
        p.ambient = trial % 3 == 0 ? 0.0f : 0.3f * u(rng);
        p.detailGain = 8.0f * u(rng);
        p.baseWeight = trial % 7 == 0 ? 1e-6f : 0.2f + 3.0f * u(rng); // the smallest k_b divides the detail most
        for (int i = 0; i + 1 < p.levels; ++i) p.weights[size_t(i)] = u(rng);
        const shading::Combination k = shading::combination(p);
        float c[shading::kMaxLevels];
        for (int i = 0; i < p.levels; ++i) c[i] = trial % 5 == 0 ? (u(rng) < 0.5f ? -1.0f : 1.0f) : 2.0f * u(rng) - 1.0f;
        const float f = trial % 4 == 0 ? 1.0f : u(rng);
        float detail, detail1;
        const float s = shading::combineTerms<float>(c, k, p.levels, f, detail);
        ASSERT_GE(s, p.ambient - 1e-6f);
        ASSERT_LE(s, 1.0f + 1e-6f);
        const float s1 = shading::combineTerms<float>(c, k, p.levels, 1.0f, detail1);
        ASSERT_NEAR(s, s1 - (1.0f - f) * detail1, 2e-6f) << "the detail's part is not linear in the falloff";
        const float b = s - detail;
        if (b > 1.0f - 1e-6f && detail < -0.05f) ++darkOnWhite;
        if (b < p.ambient + 1e-6f && detail > 0.05f) ++lightOnBlack;
        // against the clamped sum of the same detail x (Clamp with k_b = 1 and g / k_b has the
        // same b and x), without a falloff: bending acts on x, and the falloff scales what it gives
        auto q = p;
        q.combine = shading::Combine::Clamp;
        q.baseWeight = 1.0f;
        q.detailGain = p.detailGain / p.baseWeight;
        float x;
        const float clamped = shading::combineTerms<float>(c, shading::combination(q), p.levels, 1.0f, x);
        const float room = x > 0.0f ? 1.0f - b : b - p.ambient;
        ASSERT_LE(std::fabs(detail1), std::fabs(x) + 1e-6f) << "bending only ever shrinks the detail";
        if (std::fabs(x) < 0.05f * room) {
            ++small;
            // x r / sqrt(r^2 + x^2) departs from x by at most x^3 / 2r^2 <= 1.25e-3 x here
            ASSERT_NEAR(s1, clamped, 1e-4f * room + 1e-6f) << "small detail is not the clamped sum's";
        }
    }
    EXPECT_GT(darkOnWhite, 10) << "a white base coat showed no dark detail";
    EXPECT_GT(lightOnBlack, 10) << "a black base coat showed no light detail";
    EXPECT_GT(small, 100);
}

TEST(Shading, TheTermsFromDotProductsAreEquationFoursTerms)
{
    // exaggeratedTerms computes n_i.l_{i+1} as d_i - e_i d_{i+1} and |l_{i+1}| as sqrt(1 - d_{i+1}^2);
    // held here to scaleTerm and baseTerm, which project the light as eq. 4 writes it, for unit and
    // zero normals, both light projections, 1 to 8 levels
    std::mt19937 rng(11);
    std::normal_distribution<float> g;
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (const bool unit : {false, true})
        for (int trial = 0; trial < 4000; ++trial) {
            shading::Params p;
            p.levels = 1 + trial % shading::kMaxLevels;
            p.normalizeLight = unit;
            p.exaggeration = 0.5f + 20.0f * u(rng);
            p.baseExaggeration = 0.5f + 2.0f * u(rng);
            const glm::vec3 l = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
            glm::vec3 n[shading::kMaxLevels];
            for (int i = 0; i < p.levels; ++i) {
                const float r = u(rng);
                n[i] = r < 0.1f ? glm::vec3(0.0f) : r < 0.2f ? l : glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
            }
            float c[shading::kMaxLevels];
            shading::exaggeratedTerms(n, l, p, c, p.levels);
            for (int i = 0; i + 1 < p.levels; ++i) {
                const glm::vec3 li1 = l - n[i + 1] * glm::dot(n[i + 1], l);
                if (unit && std::fabs(glm::length(li1) - 1e-3f) < 1e-4f) continue; // at the cut-off, either side
                ASSERT_NEAR(c[i], shading::scaleTerm(n[i], n[i + 1], l, p.exaggeration, unit), 2e-5f * p.exaggeration)
                    << "level " << i << " of " << p.levels << (unit ? ", unit light" : "");
            }
            ASSERT_NEAR(c[p.levels - 1], shading::baseTerm(n[p.levels - 1], l, p), 1e-6f);
        }
}

TEST(Shading, DegenerateInputsGiveFiniteShades)
{
    shading::Params p;
    p.levels = 4;
    const glm::vec3 l = glm::normalize(glm::vec3(-1, 1, 1)), z(0.0f);
    const glm::vec3 cases[][4] = {
        {l, l, l, l},                         // n parallel to l at every level
        {z, z, z, z},                         // zero gradients
        {glm::vec3(1, 0, 0), l, z, -l},       // mixed, opposite
        {glm::normalize(glm::vec3(1, 1, 0)), glm::normalize(glm::vec3(1, 1, 1e-7f)), l, l},
    };
    for (const auto& c : cases) {
        for (float a : {0.001f, 1.0f, 8.0f, 1000.0f}) {
            p.exaggeration = a;
            const float e = shading::exaggerated(c, l, p);
            ASSERT_TRUE(std::isfinite(e));
            ASSERT_GE(e, 0.0f);
            ASSERT_LE(e, 1.0f);
            ASSERT_TRUE(std::isfinite(shading::lit(c[0], l, p)));
            ASSERT_TRUE(std::isfinite(shading::toon(c[0], l, p)));
        }
    }
    // a zero normal at every level shades mid-grey, lifted by the ambient term
    const glm::vec3 zs[4] = {z, z, z, z};
    EXPECT_FLOAT_EQ(shading::exaggerated(zs, l, p), p.ambient + (1 - p.ambient) * 0.5f);
}

TEST(Shading, GrazingRaysAndFailureScenesRenderWithoutNaN)
{
    const char* names[] = {"plateau", "thin-shell", "sheet", "ramp", "step"};
    for (const char* name : names) {
        const auto s = prepStack(grids::sample(grids::sceneByName(name), {48, 48, 48}), 4, stack::Filter::Bilateral);
        for (auto model : {shading::Model::None, shading::Model::Lit, shading::Model::Toon, shading::Model::Exaggerated})
            for (double az : {0.0, 90.0}) {
                render::RenderOptions ro;
                ro.model = model;
                ro.light = glm::dvec3(0, 0, 1); // from the camera: n parallel to l on facing surfaces
                auto cam = smallCamera(64);
                cam.azimuth = az;             // 90: the sheet z = 0 seen exactly edge-on
                cam.elevation = 0.0;
                const auto img = renderStack(s, ro, cam);
                expectFinite(img, std::string(name) + " " + shading::modelName(model));
            }
    }
}

namespace {

/// A stack whose level 0 is another stack's level `i` (the same grids, shared).
stack::Stack withLevelAsZero(const stack::Stack& s, int i)
{
    stack::Stack t = s;
    t.levels[0] = s.levels[size_t(i)];
    return t;
}

} // namespace

TEST(Level, LitAndToonAtLevelIShadeAsIfLevelIWereTheGradient)
{
    const auto s = prepStack(grids::sample(grids::torus(), {48, 48, 48}), 4);
    for (auto model : {shading::Model::Lit, shading::Model::Toon}) {
        render::RenderOptions at2, ref;
        at2.model = ref.model = model;
        at2.level = 2;
        const auto a = renderStack(s, at2, smallCamera(96));
        const auto b = renderStack(withLevelAsZero(s, 2), ref, smallCamera(96));
        const auto c = renderStack(s, ref, smallCamera(96));
        EXPECT_EQ(a.rgba, b.rgba) << shading::modelName(model);
        EXPECT_GT(maxDiff(a, c), 1e-3) << "level 2 differs from level 0";
    }
}

namespace {

/// RGB of pixel i rebuilt from the term layers: offset * albedo + sum_j coef_j term_j.
std::array<float, 3> fromLayers(const render::Image& img, size_t i, float offset, const float* coef)
{
    const size_t plane = size_t(img.width) * img.height * 3;
    std::array<float, 3> out{};
    for (int ch = 0; ch < 3; ++ch) {
        float v = offset * img.albedo[i * 3 + ch];
        for (int j = 0; j < img.termCount; ++j) v += coef[j] * img.terms[size_t(j) * plane + i * 3 + ch];
        out[size_t(ch)] = v;
    }
    return out;
}

render::RenderOptions layered(int levels)
{
    render::RenderOptions ro;
    ro.model = shading::Model::Exaggerated;
    ro.termLayers = true;
    ro.shade.combine = shading::Combine::Normalize; // the clamp never acts: the layers rebuild the image exactly
    ro.levels = ro.shade.levels = levels;
    ro.shade.weights = {1.0f, 0.5f, 2.0f};
    return ro;
}

} // namespace

TEST(Layers, TheTermLayersRebuildTheImageAndAZeroWeightRemovesItsTerm)
{
    const auto s = prepStack(grids::sample(grids::marschnerLobb(), {48, 48, 48}), 4);
    auto ro = layered(4);
    const auto img = renderStack(s, ro, smallCamera(96));
    ASSERT_EQ(img.termCount, 4);
    const shading::Combination k = shading::combination(ro.shade);
    const float offset = k.offset;
    const float* coef = k.coef;
    // the layers rebuild the image with the renderer's own weights ...
    double worst = 0, termEnergy[4] = {0, 0, 0, 0};
    const size_t plane = size_t(img.width) * img.height * 3;
    for (size_t i = 0; i < size_t(img.width) * img.height; ++i) {
        const auto v = fromLayers(img, i, offset, coef);
        for (int ch = 0; ch < 3; ++ch) worst = std::max(worst, double(std::fabs(v[size_t(ch)] - img.rgba[i * 4 + ch])));
        for (int j = 0; j < 4; ++j) termEnergy[j] += std::fabs(img.terms[size_t(j) * plane + i * 3]);
    }
    EXPECT_LT(worst, 1e-5);
    for (int j = 0; j < 4; ++j) EXPECT_GT(termEnergy[j], 1.0) << "term " << j << " is not empty on Marschner-Lobb";
    // ... and with weight k_1 = 0 the renderer gives what the layers give without term 1
    auto r0 = ro;
    r0.shade.weights[1] = 0.0f;
    r0.termLayers = false;
    const auto zero = renderStack(s, r0, smallCamera(96));
    const shading::Combination k0 = shading::combination(r0.shade);
    const float offset0 = k0.offset;
    coef = k0.coef;
    EXPECT_FLOAT_EQ(coef[1], 0.0f);
    worst = 0;
    for (size_t i = 0; i < size_t(img.width) * img.height; ++i) {
        const auto v = fromLayers(img, i, offset0, coef);
        for (int ch = 0; ch < 3; ++ch) worst = std::max(worst, double(std::fabs(v[size_t(ch)] - zero.rgba[i * 4 + ch])));
    }
    EXPECT_LT(worst, 1e-5);
    EXPECT_GT(maxDiff(zero, img), 1e-3) << "term 1 mattered";
}

TEST(Layers, OnAPlaneEveryScaleLayerIsZeroAndTheBaseLayerIsTheBaseCoat)
{
    // rho = 0.5 + 0.5 y: every level's normal is -y (shading normals point against the gradient)
    const auto s = prepStack(grids::sample(grids::ramp(), {32, 32, 32}), 3);
    auto ro = layered(3);
    ro.light = glm::dvec3(-1, 1, 1);
    render::CameraOptions co = smallCamera(64);
    co.elevation = 30.0;
    render::TransferFunction tf({{0.0, 1, 1, 1, 0.0f}, {0.45, 1, 1, 1, 0.0f}, {0.55, 1, 1, 1, 1.0f}, {1.0, 1, 1, 1, 1.0f}}, "wall");
    render::Scene scene(std::make_shared<const stack::Stack>(s), tf, ro);
    const render::Camera cam(co, scene.worldMin(), scene.worldMax(), glm::dvec3(0, 1, 0));
    const auto img = render::render(scene, cam, ro);
    const glm::vec3 l(glm::normalize(cam.toWorld(glm::normalize(ro.light))));
    const float cb = shading::clamp1(ro.shade.baseExaggeration * glm::dot(glm::vec3(0, -1, 0), l));
    const size_t plane = size_t(img.width) * img.height * 3;
    size_t covered = 0;
    for (size_t i = 0; i < size_t(img.width) * img.height; ++i) {
        if (img.rgba[i * 4 + 3] < 0.01f) continue;
        ++covered;
        for (int j = 0; j < 2; ++j) ASSERT_NEAR(img.terms[size_t(j) * plane + i * 3], 0.0f, 2e-4f) << "scale layer " << j;
        ASSERT_NEAR(img.terms[2 * plane + i * 3], cb * img.albedo[i * 3], 2e-4f) << "base layer";
    }
    EXPECT_GT(covered, 100u);
}

TEST(Focus, DetailFadesAwayFromThePointOfInterestAndHoldsAtIt)
{
    const auto s = prepStack(grids::sample(grids::marschnerLobb(), {48, 48, 48}), 4);
    render::RenderOptions full, near, far;
    full.model = near.model = far.model = shading::Model::Exaggerated;
    const auto all = renderStack(s, full, smallCamera(96));
    // a radius far beyond the scene: the full detail everywhere
    near.focus = glm::dvec3(0, 0, 0);
    near.focusRadius = 1e6;
    EXPECT_LT(maxDiff(renderStack(s, near, smallCamera(96)), all), 1e-5);
    // a point of interest a million radii away: the scale terms vanish everywhere, the base coat
    // keeps its weight
    far.focus = glm::dvec3(1e6, 0, 0);
    far.focusRadius = 1.0;
    far.termLayers = true;
    const auto f = renderStack(s, far, smallCamera(96));
    auto p = far.shade;
    p.levels = 4;
    const shading::Combination k = shading::combination(p);
    const float off = k.offset;
    const float* coef = k.coef;
    const size_t plane = size_t(f.width) * f.height * 3;
    double worst = 0, base = 0;
    for (size_t i = 0; i < size_t(f.width) * f.height; ++i) {
        for (int j = 0; j < 3; ++j) ASSERT_EQ(f.terms[size_t(j) * plane + i * 3], 0.0f) << "scale layer " << j;
        const float expect = off * f.albedo[i * 3] + coef[3] * f.terms[3 * plane + i * 3];
        worst = std::max(worst, double(std::fabs(expect - f.rgba[i * 4])));
        base += std::fabs(f.terms[3 * plane + i * 3]);
    }
    EXPECT_LT(worst, 1e-5);
    EXPECT_GT(base, 1.0) << "the base coat still shades";
    EXPECT_GT(maxDiff(f, all), 1e-2) << "the scene had detail to remove";
}

TEST(Layers, DepthAndNormalPlanesExistOnlyWhenAskedForAndChangeNoOtherPixel)
{
    // the renderer allocates and fills an image's depth and N planes only for a writer that
    // writes them (RenderOptions::depthLayer, normalLayer); without them every other plane holds
    // the same bits, for every model
    const auto s = prepStack(grids::sample(grids::torus(), {48, 48, 48}), 4);
    for (auto model : {shading::Model::None, shading::Model::Lit, shading::Model::Exaggerated}) {
        render::RenderOptions all, bare;
        all.model = bare.model = model;
        bare.depthLayer = bare.normalLayer = false;
        const auto a = renderStack(s, all, smallCamera(96)), b = renderStack(s, bare, smallCamera(96));
        const std::string what = shading::modelName(model);
        EXPECT_EQ(a.rgba, b.rgba) << what;
        EXPECT_GT(coverage(a), 0.05) << what;
        ASSERT_EQ(a.depth.size(), a.rgba.size() / 4) << what;
        ASSERT_EQ(a.normal.size(), a.rgba.size() / 4 * 3) << what;
        EXPECT_GT(*std::max_element(a.depth.begin(), a.depth.end()), 0.0f) << what;
        if (model != shading::Model::None) { // unlit samples have no normal (the N plane stays 0)
            EXPECT_GT(*std::max_element(a.normal.begin(), a.normal.end()), 0.5f) << what;
        }
        EXPECT_TRUE(b.depth.empty()) << what;
        EXPECT_TRUE(b.normal.empty()) << what;
        // either plane alone holds the bits it holds beside the other
        render::RenderOptions depthOnly = all, normalOnly = all;
        depthOnly.normalLayer = false;
        normalOnly.depthLayer = false;
        const auto d = renderStack(s, depthOnly, smallCamera(96)), n = renderStack(s, normalOnly, smallCamera(96));
        EXPECT_EQ(d.depth, a.depth) << what;
        EXPECT_EQ(n.normal, a.normal) << what;
        EXPECT_TRUE(d.normal.empty() && n.depth.empty()) << what;
        // a writer asked for a plane the image lacks refuses, and writes nothing
        const std::string out = tst::tempDir("layers") + "/bare.exr";
        image::ExrOptions eo;
        eo.depth = true;
        EXPECT_THROW(image::writeExr(out, b, eo), Error) << what;
        EXPECT_FALSE(tst::exists(out)) << what;
    }
}

namespace {

/// The batched exaggerated shader (push, run) against its one-sample path (operator()) at the same
/// points: every lane's shade, normal and terms must be the same bits, for 1 to 4 lanes pending.
template<int L>
void expectBatchEqualsOneByOne(const render::Scene& scene, const render::RenderOptions& ro, const glm::vec3& light,
                               std::mt19937& rng, int trials)
{
    shading::Params p = ro.shade;
    p.levels = L;
    const render::detail::FrameContext f{scene, ro, p, light};
    render::detail::ShadeExaggerated<L> one(f), batch(f);
    std::uniform_int_distribution<int> cell(-2, 17), lanes(1, 4);
    std::uniform_real_distribution<float> frac(0.0f, 1.0f);
    const openvdb::Vec3d o(-5, 3, 40), d(0.3, -0.2, -0.9);
    one.beginRay(o, d);
    batch.beginRay(o, d);
    const render::SampleSite site{-1, openvdb::Coord()}; // no brick: the pack's tree
    for (int trial = 0; trial < trials; ++trial) {
        const int n = lanes(rng);
        render::LatticePoint pts[4];
        double ts[4];
        for (int j = 0; j < n; ++j) {
            pts[j].cell = openvdb::Coord(cell(rng), cell(rng), cell(rng)); // inside the sphere's normals and out
            pts[j].u = frac(rng), pts[j].v = frac(rng), pts[j].w = frac(rng);
            ts[j] = 40.0 * frac(rng);
            ASSERT_EQ(batch.push(pts[j], ts[j], site), j);
        }
        ASSERT_EQ(batch.pending(), n);
        float s[4], terms[shading::kMaxLevels][4];
        glm::vec3 n0[4];
        batch.run(s, n0, terms);
        ASSERT_EQ(batch.pending(), 0);
        for (int j = 0; j < n; ++j) {
            glm::vec3 m0;
            float t1[shading::kMaxLevels];
            const float s1 = one(pts[j], ts[j], site, m0, t1);
            ASSERT_EQ(s[j], s1) << "lane " << j << " of " << n << ", " << L << " levels";
            ASSERT_TRUE(n0[j] == m0) << "lane " << j;
            for (int i = 0; i < L; ++i) ASSERT_EQ(terms[i][j], t1[i]) << "term " << i << ", lane " << j;
        }
    }
}

} // namespace

TEST(Shading, TheBatchedShaderGivesEachLaneTheUnbatchedShadesBits)
{
    // the integrator shades exaggerated samples 4 at once (ShadeExaggerated::push, run): its
    // lanes must compute what the one-sample path does, bit for bit, so batching never changes
    // an image; with both light projections and a point of interest, every combination, 1 to 4 levels
    const auto s = prepStack(grids::sample(grids::sphere(), {16, 16, 16}), 4);
    render::RenderOptions ro;
    const render::Scene scene(std::make_shared<const stack::Stack>(s), render::TransferFunction::preset("auto", frameOf(s)), ro);
    std::mt19937 rng(5);
    const glm::vec3 light = glm::normalize(glm::vec3(-1, 2, 0.5f));
    for (const bool unitLight : {false, true})
        for (const bool focus : {false, true})
            for (const auto mode : {shading::Combine::Soft, shading::Combine::Clamp, shading::Combine::Normalize}) {
                render::RenderOptions o = ro;
                o.shade.normalizeLight = unitLight;
                o.shade.combine = mode;
                if (focus) o.focus = glm::dvec3(8, 8, 8), o.focusRadius = 5.0;
                expectBatchEqualsOneByOne<1>(scene, o, light, rng, 300);
                expectBatchEqualsOneByOne<2>(scene, o, light, rng, 300);
                expectBatchEqualsOneByOne<3>(scene, o, light, rng, 300);
                expectBatchEqualsOneByOne<4>(scene, o, light, rng, 300);
            }
}

namespace {

/// The exaggerated shader one sample at a time (its one-sample path, operator(): the scalar
/// body) instead of in batches of 4-float lanes.
template<int L>
struct OneByOne : render::detail::ShadeExaggerated<L> {
    static constexpr int kBatch = 1;
    using render::detail::ShadeExaggerated<L>::ShadeExaggerated;
    float shadeOne(const render::LatticePoint& p, double t, const render::SampleSite& site, glm::vec3& n0, float* terms)
    {
        return (*this)(p, t, site, n0, terms);
    }
};

} // namespace

TEST(Shading, TheBatchingIntegratorMakesTheOneSampleIntegratorsImage)
{
    // render() shades exaggerated samples 4 at a time; the integrator run one sample at a time
    // (the same shader with kBatch = 1) must give the same bits in every layer, with and without
    // term layers, depth and N planes and a point of interest, skipping and not
    const auto s = prepStack(grids::sample(grids::sphere(), {24, 24, 24}), 4);
    render::RenderOptions ro;
    const render::Scene scene(std::make_shared<const stack::Stack>(s), render::TransferFunction::preset("auto", frameOf(s)), ro);
    render::CameraOptions co;
    co.width = 72, co.height = 56;
    co.azimuth = 25;
    const render::Camera cam = render::cameraFor(scene, co);
    for (const bool layers : {false, true})
        for (const int planes : {0, 1, 2, 3}) // bit 0: a depth plane, bit 1: an N plane
            for (const bool focus : {false, true})
                for (const bool skip : {true, false}) {
                    const bool depth = planes & 1, normals = planes & 2;
                    const bool aux = layers || depth || normals; // the instantiation render() takes
                    render::RenderOptions o = ro;
                    o.termLayers = layers;
                    o.depthLayer = depth;
                    o.normalLayer = normals;
                    o.skip = skip;
                    if (focus) o.focus = glm::dvec3(0, 0, 0), o.focusRadius = 4.0;
                    const render::Image batched = render::render(scene, cam, o);
                    shading::Params p = o.shade;
                    p.levels = 4;
                    const render::detail::FrameContext f{scene, o, p, glm::vec3(glm::normalize(cam.toWorld(glm::normalize(o.light))))};
                    render::Image one;
                    one.width = cam.width(), one.height = cam.height();
                    const size_t n = size_t(one.width) * one.height;
                    one.rgba.assign(n * 4, 0.0f);
                    if (depth) one.depth.assign(n, 0.0f);
                    if (normals) one.normal.assign(n * 3, 0.0f);
                    if (layers) one.termCount = 4, one.albedo.assign(n * 3, 0.0f), one.terms.assign(n * 3 * 4, 0.0f);
                    const int tile = 16, tx = (one.width + tile - 1) / tile, ty = (one.height + tile - 1) / tile;
                    render::detail::FrameStats stats;
                    Progress bar("test", uint64_t(tx) * ty, false);
                    const render::detail::FrameJob job{scene, o, f, cam, one, tx, tile};
                    const auto march = [&](auto skipC, auto layersC, auto auxC) {
                        constexpr bool L = decltype(layersC)::value, A = decltype(auxC)::value;
                        if constexpr (decltype(skipC)::value)
                            render::detail::marchTiles<render::LatticeWalk, OneByOne<4>, L, A>(job, stats, bar);
                        else
                            render::detail::marchTiles<render::DenseWalk, OneByOne<4>, L, A>(job, stats, bar);
                    };
                    using T = std::true_type;
                    using F = std::false_type;
                    if (skip && layers) march(T(), T(), T());
                    if (skip && !layers && aux) march(T(), F(), T());
                    if (skip && !aux) march(T(), F(), F());
                    if (!skip && layers) march(F(), T(), T());
                    if (!skip && !layers && aux) march(F(), F(), T());
                    if (!skip && !aux) march(F(), F(), F());
                    uint64_t shaded = 0;
                    for (const auto& t : stats) shaded += t.shaded;
                    ASSERT_GT(shaded, 1000u) << "the scene shades too little to test";
                    const std::string what = std::string(layers ? "layers" : "no layers") + (depth ? ", depth" : "") +
                                             (normals ? ", N" : "") + (focus ? ", focus" : "") + (skip ? ", skip" : ", no skip");
                    EXPECT_EQ(batched.rgba, one.rgba) << what;
                    EXPECT_EQ(batched.depth, one.depth) << what;
                    EXPECT_EQ(batched.normal, one.normal) << what;
                    EXPECT_EQ(batched.albedo, one.albedo) << what;
                    EXPECT_EQ(batched.terms, one.terms) << what;
                    EXPECT_EQ(batched.depth.size(), depth ? n : 0u) << what;
                    EXPECT_EQ(batched.normal.size(), normals ? n * 3 : 0u) << what;
                }
}

TEST(Look, ShadeFractionsAndFormCorrelationAreMeasuredOnTheEffectiveShade)
{
    // Pictures of 128 x 128 inside a transparent border: an unshaded image of a colour that
    // varies (the transfer function's), and shaded images = unshaded times a known shade field.
    const int N = 128, W = N + 4;
    auto picture = [&](auto shade) {
        image::Image img;
        img.width = img.height = W;
        img.rgba.assign(size_t(W) * W * 4, 0.0f);
        for (int y = 0; y < N; ++y)
            for (int x = 0; x < N; ++x) {
                float* p = img.rgba.data() + 4 * (size_t(y + 2) * W + x + 2);
                const float s = shade(x, y);
                p[0] = s * 0.9f, p[1] = s * (0.3f + 0.5f * float(y) / N), p[2] = s * 0.2f; // premultiplied, alpha 1
                p[3] = 1.0f;
            }
        return img;
    };
    const auto unshaded = picture([](int, int) { return 1.0f; });
    // a smooth light from the left, as lit shading gives it, from 0.2 to 1 (no black, and white
    // only on the last 1/16 of the columns)
    auto smooth = [&](int x, int) { return 0.2f + 0.8f * float(x) / float(N - 1); };
    const auto lit = image::lookStats(picture(smooth), unshaded);
    EXPECT_NEAR(lit.coverage, double(N * N) / double(W * W), 1e-9);
    EXPECT_EQ(lit.black, 0.0);
    EXPECT_NEAR(lit.white, 0.0625, 1.0 / N);
    EXPECT_NEAR(image::formCorrelation(lit, lit), 1.0, 1e-9);
    // the same light reversed: the form runs against lit's
    const auto against = image::lookStats(picture([&](int x, int y) { return smooth(N - 1 - x, y); }), unshaded);
    EXPECT_LT(image::formCorrelation(against, lit), -0.99);
    // blotches clipped to black and white over the light, 16 px across (the failure this
    // measure exists for): a percentile range of the blurred image would rise; the correlation
    // falls and the fractions say what clipped
    auto blotched = [&](int x, int y) {
        const bool on = ((x / 16) * 7 + (y / 16) * 3) % 5 < 2;
        const bool dark = ((x / 16) + 2 * (y / 16)) % 3 == 0;
        return on ? (dark ? 0.0f : 1.0f) : smooth(x, y);
    };
    const auto b = image::lookStats(picture(blotched), unshaded);
    size_t zero = 0, one = 0, dk = 0;
    for (int y = 0; y < N; ++y)
        for (int x = 0; x < N; ++x) zero += blotched(x, y) < 0.05f, one += blotched(x, y) > 0.95f, dk += blotched(x, y) < 0.15f;
    EXPECT_NEAR(b.black, double(zero) / (N * N), 1e-9);
    EXPECT_NEAR(b.white, double(one) / (N * N), 1e-9);
    EXPECT_NEAR(b.dark, double(dk) / (N * N), 1e-9);
    EXPECT_GT(b.black, 0.1);
    EXPECT_LT(image::formCorrelation(b, lit), 0.8);
    // a soft clip that keeps the blotches just off black is no longer black, but still dark
    const auto soft = image::lookStats(picture([&](int x, int y) { return std::max(0.08f, blotched(x, y)); }), unshaded);
    EXPECT_EQ(soft.black, 0.0);
    EXPECT_NEAR(soft.dark, b.dark, 1e-9);
    // a fine pattern over the light: detail rises, the form still follows the light
    const auto fine = image::lookStats(picture([&](int x, int y) { return smooth(x, y) * (0.8f + 0.2f * float((x + y) % 2)); }), unshaded);
    EXPECT_GT(image::formCorrelation(fine, lit), 0.99);
    EXPECT_GT(fine.detail, 3.0 * lit.detail);
    EXPECT_THROW(image::lookStats(picture(smooth), image::Image{}), Error);
    // a view the unshaded image does not cover has no shade statistics, and correlates with nothing
    auto clear = unshaded;
    for (size_t i = 3; i < clear.rgba.size(); i += 4) clear.rgba[i] = 0.0f;
    const auto none = image::lookStats(picture(smooth), clear);
    EXPECT_EQ(none.coverage, 0.0);
    EXPECT_TRUE(none.shade12.empty());
    EXPECT_EQ(image::formCorrelation(none, lit), 0.0);
    // statistics of images of another size are not compared
    image::Image small;
    small.width = small.height = 8;
    small.rgba.assign(8 * 8 * 4, 1.0f);
    EXPECT_THROW(image::formCorrelation(image::lookStats(small, small), lit), Error);
}

namespace {

/// The look statistics of a stack's lit and default exaggerated images (256 px, the small camera),
/// each against the stack's unshaded image.
std::pair<image::LookStats, image::LookStats> litAndExaggerated(const stack::Stack& s)
{
    render::RenderOptions none, lit, ex;
    none.model = shading::Model::None;
    lit.model = shading::Model::Lit;
    ex.model = shading::Model::Exaggerated;
    const auto u = renderStack(s, none, smallCamera(256));
    return {image::lookStats(renderStack(s, lit, smallCamera(256)), u), image::lookStats(renderStack(s, ex, smallCamera(256)), u)};
}

} // namespace

TEST(Look, TheDefaultExaggeratedShadingKeepsTheSpheresFormWithoutClipping)
{
    // A smooth surface has no scale terms: its form must come from the base coat and follow lit
    // shading's (correlation of the large-scale shade), with at most 2% of it black and at most
    // 0.1 more of it white than lit gives (the look benchmark's bounds).
    const auto [a, b] = litAndExaggerated(prepStack(grids::sample(grids::sphere(), {64, 64, 64}), 4, stack::Filter::Bilateral));
    const double r = image::formCorrelation(b, a);
    std::printf("sphere: form correlation %.3f; black %.3f (lit %.3f), white %.3f (lit %.3f)\n", r, b.black, a.black, b.white, a.white);
    EXPECT_GT(image::formCorrelation(a, a), 0.999);
    EXPECT_GE(r, 0.95);
    EXPECT_LE(b.black, 0.02);
    EXPECT_LE(b.white, a.white + 0.10);
}

TEST(Look, TheDefaultExaggeratedShadingAddsDetailWithoutClippingOnMarschnerLobb)
{
    // A surface with ripples at several scales (Marschner-Lobb, 64^3): the default adds detail
    // over lit's and keeps lit's large-scale light and dark, with at most 2% of the surface black
    // (the look benchmark holds the real volumes to 1.6x lit's detail; this sampling's ripples
    // are a few voxels wide, and lit already shows much of them). The earlier default (the
    // terms' sum times 3, clamped, at a = 10) clipped 0.10 of it to black.
    const auto [a, b] = litAndExaggerated(prepStack(grids::sample(grids::marschnerLobb(), {64, 64, 64}), 4));
    const double r = image::formCorrelation(b, a);
    std::printf("Marschner-Lobb: form correlation %.3f, detail %.2fx lit, black %.3f, white %.3f (lit %.3f)\n", r,
                b.detail / a.detail, b.black, b.white, a.white);
    EXPECT_GE(r, 0.9);
    EXPECT_GE(b.detail, 1.2 * a.detail);
    EXPECT_LE(b.black, 0.02);
    EXPECT_LE(b.white, a.white + 0.10);
}

