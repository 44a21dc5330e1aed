// The renderer's invariants and the shading models' properties.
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
#include <gtest/gtest.h>
#include <Imath/half.h>
#include <OpenImageIO/imageio.h>
#include <openvdb/tools/Interpolation.h>
#include <tbb/task_arena.h>
#include <cmath>
#include <random>

using namespace exshade;

namespace {

stack::Stack prepStack(const io::Volume& v, int levels = 4, stack::Filter f = stack::Filter::Gaussian)
{
    stack::PrepOptions o;
    o.smooth.levels = levels;
    o.smooth.filter = f;
    return stack::prepare(v, o).stack;
}

render::ValueFrame frameOf(const stack::Stack& s)
{
    return render::ValueFrame::of(s.info.thresholdLo, s.info.p99, s.info.valueMin, s.info.valueMax);
}

render::Image renderStack(const stack::Stack& s, render::RenderOptions ro, render::CameraOptions co,
                          const render::TransferFunction* tf = nullptr, render::RenderStats* stats = nullptr)
{
    const auto t = tf ? *tf : render::TransferFunction::preset("auto", frameOf(s));
    render::Scene scene(std::make_shared<const stack::Stack>(s), t, ro);
    const render::Camera cam = render::cameraFor(scene, co);
    return render::render(scene, cam, ro, stats);
}

double maxDiff(const render::Image& a, const render::Image& b)
{
    double m = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) m = std::max(m, double(std::fabs(a.rgba[i] - b.rgba[i])));
    return m;
}

double rmsDiff(const render::Image& a, const render::Image& b)
{
    double s = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) s += double(a.rgba[i] - b.rgba[i]) * double(a.rgba[i] - b.rgba[i]);
    return std::sqrt(s / double(a.rgba.size()));
}

void expectFinite(const render::Image& img, const std::string& what)
{
    for (float v : img.rgba) ASSERT_TRUE(std::isfinite(v)) << what;
    for (float v : img.depth) ASSERT_TRUE(std::isfinite(v)) << what;
    for (float v : img.normal) ASSERT_TRUE(std::isfinite(v)) << what;
}

double coverage(const render::Image& img)
{
    double a = 0;
    for (size_t i = 3; i < img.rgba.size(); i += 4) a += img.rgba[i];
    return a / (img.rgba.size() / 4);
}

render::CameraOptions smallCamera(int n = 128)
{
    render::CameraOptions c;
    c.width = c.height = n;
    return c;
}

} // namespace

TEST(Skipping, SameImageOnTheSparseScene)
{
    const auto s = prepStack(grids::sparseBlobs(256), 3);
    render::RenderOptions on, off;
    off.skip = false;
    for (auto model : {shading::Model::None, shading::Model::Exaggerated}) {
        on.model = off.model = model;
        render::RenderStats son, soff;
        const auto a = renderStack(s, on, smallCamera(), nullptr, &son);
        const auto b = renderStack(s, off, smallCamera(), nullptr, &soff);
        expectFinite(a, "skip");
        EXPECT_GT(coverage(a), 0.02) << "the blobs are in view";
        EXPECT_LE(maxDiff(a, b), 1e-5);
        EXPECT_GT(son.jumps, 0u);
        EXPECT_LT(son.samples * 5, soff.samples) << "skipping saves most samples on a sparse scene";
    }
}

TEST(Skipping, WithoutBricksTheWalkGathersEachLeafsBlockAndTheImageIsBitIdentical)
{
    // over the bricks' budget the scene builds none, and the skipping marcher reads the blocks the
    // walk gathers as it enters each leaf: the same values, so the same bits, in every plane
    const auto st = std::make_shared<const stack::Stack>(prepStack(grids::sparseBlobs(256), 3));
    const auto tf = render::TransferFunction::preset("auto", frameOf(*st));
    for (int m = 0; m < 3; ++m) {
        render::RenderOptions with, without;
        with.model = m == 0 ? shading::Model::None : m == 1 ? shading::Model::Lit : shading::Model::Exaggerated;
        without = with;
        without.brickBytes = 0;
        const render::Scene a(st, tf, with), b(st, tf, without);
        ASSERT_FALSE(a.bricks().empty());
        ASSERT_TRUE(b.bricks().empty()) << "a budget of 0 bytes builds no bricks";
        auto co = smallCamera(96);
        co.azimuth = 30.0 + 70.0 * m;
        co.elevation = 20.0;
        const render::Camera ca = render::cameraFor(a, co), cb = render::cameraFor(b, co);
        render::RenderStats sa, sb;
        const auto ia = render::render(a, ca, with, &sa), ib = render::render(b, cb, without, &sb);
        EXPECT_GT(coverage(ia), 0.02);
        EXPECT_EQ(sa.samples, sb.samples);
        ASSERT_EQ(ia.rgba.size(), ib.rgba.size());
        EXPECT_TRUE(ia.rgba == ib.rgba) << "model " << m;
        EXPECT_TRUE(ia.depth == ib.depth) << "model " << m;
        EXPECT_TRUE(ia.normal == ib.normal) << "model " << m;
    }
}

TEST(Skipping, ATransferFunctionThatShowsNothingMarchesNoSampleAndLeavesTheImageClear)
{
    // every value of the blobs lies below the ramp: the occupancy is empty, no ray is marched
    // with skipping, and without it every sample is transparent; both images are clear
    const auto s = prepStack(grids::sparseBlobs(128), 2);
    const double top = s.info.valueMax;
    const render::TransferFunction none({{top + 1.0, 1, 1, 1, 0}, {top + 2.0, 1, 1, 1, 1}}, "above");
    render::RenderOptions on, off;
    off.skip = false;
    render::RenderStats son, soff;
    const auto a = renderStack(s, on, smallCamera(64), &none, &son);
    const auto b = renderStack(s, off, smallCamera(64), &none, &soff);
    EXPECT_EQ(son.samples, 0u);
    EXPECT_GT(soff.samples, 0u) << "without skipping the box is still marched";
    for (float v : a.rgba) ASSERT_EQ(v, 0.0f);
    for (float v : b.rgba) ASSERT_EQ(v, 0.0f);
}

TEST(Skipping, SameImageOnARealVolumeFromEveryAngle)
{
    const std::string path = "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den";
    if (!tst::exists(path)) GTEST_SKIP() << path << " is missing: scripts/setup.sh installs libvolpack1-dev";
    io::ImportOptions io;
    io.dims = std::array<int, 3>{128, 128, 84};
    io.offset = 62;
    const auto s = prepStack(io::readRaw(path, io), 3);
    render::RenderOptions on, off;
    off.skip = false;
    for (double az : {0.0, 37.0, 90.0, 211.0})
        for (double el : {-60.0, 15.0, 89.0}) {
            auto cam = smallCamera(96);
            cam.azimuth = az;
            cam.elevation = el;
            const auto a = renderStack(s, on, cam), b = renderStack(s, off, cam);
            EXPECT_LE(maxDiff(a, b), 1e-5) << "azimuth " << az << " elevation " << el;
            EXPECT_GT(coverage(a), 0.05);
        }
}

TEST(Threads, OneThreadAndAllThreadsGiveTheSameImage)
{
    const auto s = prepStack(grids::sample(grids::torus(), {64, 64, 64}), 4);
    render::RenderOptions ro;
    render::Image one, all;
    tbb::task_arena single(1);
    single.execute([&] { one = renderStack(s, ro, smallCamera(160)); });
    all = renderStack(s, ro, smallCamera(160));
    EXPECT_EQ(one.rgba, all.rgba);
    EXPECT_EQ(one.depth, all.depth);
    EXPECT_GT(coverage(one), 0.05);
}

TEST(Step, HalvingTheStepChangesTheImageLessEachTime)
{
    const auto s = prepStack(grids::sample(grids::sphere(0.6, 0.3), {64, 64, 64}), 3);
    const render::TransferFunction tf({{0.0, 1, 1, 1, 0.0f}, {1.0, 1, 1, 1, 0.3f}}, "ramp");
    std::vector<render::Image> imgs;
    for (double step : {2.0, 1.0, 0.5, 0.25, 0.125}) {
        render::RenderOptions ro;
        ro.model = shading::Model::Lit;
        ro.step = step;
        imgs.push_back(renderStack(s, ro, smallCamera(96), &tf));
    }
    double prev = INFINITY;
    for (size_t i = 0; i + 1 < imgs.size(); ++i) {
        const double d = rmsDiff(imgs[i], imgs[i + 1]);
        std::printf("step halving %zu: rms change %.3g\n", i, d);
        EXPECT_LT(d, prev);
        prev = d;
    }
    EXPECT_GT(coverage(imgs.back()), 0.2);
}

TEST(Termination, AnEarlyStopLeavesOutAtMostOneMinusItsOpacityAndChangesNoRayItDidNotStop)
{
    // a translucent ramp, so rays build opacity over many samples: a ray stopped at opacity
    // A >= a leaves out what lies behind, weighted by 1 - A <= 1 - a (colour times shade <= 1
    // here); the sums it made are a prefix of the unstopped ray's, so nothing is ever larger,
    // and a ray that never reached a is the unstopped ray, bit for bit
    const auto s = prepStack(grids::sample(grids::sphere(0.7, 0.3), {64, 64, 64}), 4);
    const render::TransferFunction tf({{0.0, 1, 0.8, 0.6, 0.0f}, {0.5, 1, 1, 1, 0.15f}, {1.0, 1, 1, 1, 0.15f}},
                                      "translucent");
    const std::pair<shading::Model, bool> cases[] = {{shading::Model::Exaggerated, true}, {shading::Model::Lit, true},
                                                     {shading::Model::None, true}, {shading::Model::Exaggerated, false}};
    for (const auto& [model, skip] : cases) {
        render::RenderOptions full;
        full.model = model;
        full.skip = skip;
        full.termination = 1.0;
        render::RenderStats sfull;
        const auto ref = renderStack(s, full, smallCamera(96), &tf, &sfull);
        uint64_t lastSamples = sfull.samples;
        for (double a : {0.998, 0.99, 0.9, 0.6}) {
            SCOPED_TRACE(shading::modelName(model) + (skip ? "" : " --no-skip") + " termination " + std::to_string(a));
            render::RenderOptions ro = full;
            ro.termination = a;
            render::RenderStats st;
            const auto img = renderStack(s, ro, smallCamera(96), &tf, &st);
            size_t stopped = 0;
            for (size_t p = 0; p < img.rgba.size() / 4; ++p) {
                const float A = img.rgba[p * 4 + 3];
                if (A >= a) ++stopped;
                for (int ch = 0; ch < 4; ++ch) {
                    const float e = img.rgba[p * 4 + ch], f = ref.rgba[p * 4 + ch];
                    if (A < a) {
                        ASSERT_EQ(e, f) << "pixel " << p << ": a ray that was not stopped";
                    }
                    ASSERT_LE(e, f) << "pixel " << p;
                    ASSERT_LE(f - e, (1.0 - a) * (1.0 + 1e-5) + 1e-6) << "pixel " << p << " channel " << ch;
                }
            }
            EXPECT_GT(stopped, img.rgba.size() / 4 / 20) << "the threshold must stop rays for the test to mean anything";
            EXPECT_LT(st.samples, lastSamples) << "a lower threshold marches fewer samples";
            lastSamples = st.samples;
        }
    }
}

TEST(Lighting, ASphereIsBrightestWhereNDotLIsLargestAndSymmetricAboutTheLightPlane)
{
    const auto s = prepStack(grids::sample(grids::sphere(0.6, 0.08), {80, 80, 80}), 2);
    const render::TransferFunction tf({{0.0, 1, 1, 1, 0.0f}, {0.3, 1, 1, 1, 1.0f}, {1.0, 1, 1, 1, 1.0f}}, "solid");
    render::RenderOptions ro;
    ro.model = shading::Model::Lit;
    ro.shade.ambient = 0.0f;
    render::CameraOptions cam = smallCamera(129);
    cam.orthographic = true;
    cam.elevation = 0.0;
    const auto img = renderStack(s, ro, cam, &tf);
    const int n = img.width;
    double best = -1;
    int bx = 0, by = 0;
    double asym = 0, total = 0;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const float v = img.rgba[(size_t(y) * n + x) * 4];
            if (v > best) { best = v; bx = x; by = y; }
            const float m = img.rgba[(size_t(x) * n + y) * 4]; // the mirror across the light's plane
            asym += std::fabs(v - m);
            total += v;
        }
    // the light (-1, 1, 1) in camera space: the brightest point lies up and to the left, at 135
    // degrees, sqrt(2/3) of the way out to the rim
    const double c = (n - 1) / 2.0;
    const double ang = std::atan2(c - by, bx - c) * 180.0 / M_PI;
    EXPECT_NEAR(ang, 135.0, 8.0) << bx << "," << by;
    double rim = 0; // the sphere's radius in pixels, from the alpha of the middle row
    for (int x = 0; x < n; ++x) rim += img.rgba[(size_t(n / 2) * n + x) * 4 + 3];
    const double r = std::hypot(bx - c, by - c);
    EXPECT_NEAR(r / (rim / 2), std::sqrt(2.0 / 3.0), 0.12);
    EXPECT_LT(asym / total, 0.01) << "not symmetric about the light's plane";
    expectFinite(img, "lit sphere");
}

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
    // is linear in the falloff (pre-shading's and the point of interest's contract)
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

TEST(Exr, RoundTripKeepsChannelsSizeAndMetadata)
{
    const auto s = prepStack(grids::sample(grids::torus(), {40, 40, 40}), 3);
    render::RenderOptions ro;
    auto cam = smallCamera(50);
    cam.height = 30;
    const auto img = renderStack(s, ro, cam);
    const std::string dir = tst::tempDir("exr");
    image::ExrOptions o;
    o.depth = o.normal = true;
    o.floatPixels = true;
    o.attributes["commandLine"] = "exshade-render torus.vdb -o t.exr";
    o.attributes["shading"] = "exaggerated";
    image::writeExr(dir + "/t.exr", img, o);
    const auto back = image::readExr(dir + "/t.exr");
    EXPECT_EQ(back.width, 50);
    EXPECT_EQ(back.height, 30);
    const std::vector<std::string> want{"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"};
    auto sorted = back.channels;
    EXPECT_EQ(back.channels.size(), want.size());
    for (const auto& c : want) EXPECT_NE(std::find(sorted.begin(), sorted.end(), c), sorted.end()) << c;
    EXPECT_EQ(back.attributes.at("commandLine"), "exshade-render torus.vdb -o t.exr");
    EXPECT_EQ(back.attributes.at("shading"), "exaggerated");
    // float pixels come back exactly, channel by channel
    const int nc = int(back.channels.size());
    auto idx = [&](const std::string& name) { return int(std::find(back.channels.begin(), back.channels.end(), name) - back.channels.begin()); };
    for (int i = 0; i < 50 * 30; ++i) {
        ASSERT_EQ(back.pixels[size_t(i) * nc + idx("A")], img.rgba[size_t(i) * 4 + 3]);
        ASSERT_EQ(back.pixels[size_t(i) * nc + idx("Z")], img.depth[i]);
        ASSERT_EQ(back.pixels[size_t(i) * nc + idx("N.Y")], img.normal[size_t(i) * 3 + 1]);
    }
    image::ExrOptions h;
    image::writeExr(dir + "/h.exr", img, h);
    const auto hb = image::readExr(dir + "/h.exr");
    EXPECT_EQ(hb.channels.size(), 4u);
    EXPECT_EQ(hb.pixelType, "half");
}

TEST(Exr, AnIndependentReaderSeesTheSamePixelsAndPreview)
{
    // exshade writes EXR with OpenEXR and PNG with libpng; OpenImageIO, reading them back on its
    // own, must see the same channels, half-rounded values, and the sRGB preview's bytes.
    const auto s = prepStack(grids::sample(grids::torus(), {40, 40, 40}), 2);
    auto cam = smallCamera(40);
    cam.height = 24;
    const auto img = renderStack(s, render::RenderOptions{}, cam);
    const std::string dir = tst::tempDir("exr-oiio");
    image::ExrOptions o;
    o.depth = true;
    o.attributes["shading"] = "exaggerated";
    image::writeExr(dir + "/h.exr", img, o);
    image::writePng(dir + "/p.png", img, {1.0f, 1.0f, 1.0f});
    auto in = OIIO::ImageInput::open(dir + "/h.exr");
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec spec = in->spec();
    ASSERT_EQ(spec.width, 40);
    ASSERT_EQ(spec.height, 24);
    ASSERT_EQ(spec.nchannels, 5);
    EXPECT_EQ(spec.format, OIIO::TypeDesc::HALF);
    EXPECT_EQ(spec.get_string_attribute("exshade:shading"), "exaggerated");
    std::vector<float> px(size_t(40) * 24 * 5);
    ASSERT_TRUE(in->read_image(0, 0, 0, 5, OIIO::TypeDesc::FLOAT, px.data()));
    auto channel = [&](const char* name) { return spec.channelindex(name); };
    ASSERT_GE(channel("A"), 0);
    ASSERT_GE(channel("Z"), 0);
    double worst = 0;
    size_t covered = 0;
    for (size_t i = 0; i < size_t(40) * 24; ++i) {
        for (int c = 0; c < 4; ++c) {
            const float want = float(half(img.rgba[i * 4 + c]));
            const float got = px[i * 5 + size_t(channel(std::string(1, "RGBA"[c]).c_str()))];
            worst = std::max(worst, double(std::fabs(got - want)));
        }
        covered += img.rgba[i * 4 + 3] > 0.5f;
        EXPECT_EQ(px[i * 5 + size_t(channel("Z"))], float(half(img.depth[i])));
    }
    EXPECT_EQ(worst, 0.0) << "every channel equals the image rounded to half";
    EXPECT_GT(covered, 40u) << "the torus covers part of the image";
    in->close();
    auto png = OIIO::ImageInput::open(dir + "/p.png");
    ASSERT_TRUE(png) << OIIO::geterror();
    ASSERT_EQ(png->spec().nchannels, 3);
    std::vector<uint8_t> rgb(size_t(40) * 24 * 3);
    ASSERT_TRUE(png->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, rgb.data()));
    for (size_t i = 0; i < size_t(40) * 24; ++i) {
        const float a = img.rgba[i * 4 + 3];
        for (int c = 0; c < 3; ++c)
            ASSERT_EQ(int(rgb[i * 3 + c]), int(std::lround(image::linearToSrgb(img.rgba[i * 4 + c] + (1 - a)) * 255.0f))) << i;
    }
}

TEST(TransferFunction, PiecewiseLinearAndSkippingTableAgree)
{
    const render::TransferFunction tf({{10, 0, 0, 0, 0}, {20, 1, 1, 1, 0.5f}, {30, 1, 1, 1, 0}, {40, 1, 0, 0, 0}}, "band");
    EXPECT_FLOAT_EQ(tf.evaluate(15)[3], 0.25f);
    EXPECT_FALSE(tf.anyVisible(0, 10));
    EXPECT_TRUE(tf.anyVisible(5, 12));
    EXPECT_TRUE(tf.anyVisible(0, 100)); // the band in the middle: both ends transparent
    EXPECT_FALSE(tf.anyVisible(30, 40));
    const render::TransferTable table(tf, 0.5);
    for (float a = 0; a < 50; a += 0.37f)
        for (float b = a; b < 50; b += 1.13f) {
            bool any = false;
            for (float v = a; v <= b; v += 0.01f) any |= table(v)[3] > 0.0f;
            if (any) {
                ASSERT_TRUE(table.anyVisible(a, b)) << a << " " << b;
            }
        }
}

TEST(TransferFunction, TheTableStaysFiniteAtTheEdgesOfFloat)
{
    // points beyond float's range are refused; points closer than a float resolves, or a NaN
    // value looked up, give finite table entries (fuzz_colormap_json, finding 17)
    EXPECT_THROW(render::TransferFunction({{0, 0, 0, 0, 0}, {4e67, 1, 1, 1, 1}}), UsageError);
    EXPECT_THROW(render::TransferFunction({{-2e30, 0, 0, 0, 0}, {1, 1, 1, 1, 1}}), UsageError);
    for (double gap : {1e-40, 1e-300, 0.0}) {
        const render::TransferFunction tf({{1e-3, 0, 0, 0, 0}, {1e-3 + gap, 1, 1, 1, 1}}, "step");
        const render::TransferTable table(tf, 0.5);
        for (float v : {-1.0f, 0.0f, 1e-3f, 2e-3f, 1e30f, -INFINITY, INFINITY, NAN}) {
            const auto c = table(v);
            for (float x : c) ASSERT_TRUE(std::isfinite(x)) << gap << " " << v;
            if (v >= 2e-3f) {
                EXPECT_GT(c[3], 0.0f) << gap << " " << v << ": above the step";
            }
            if (v <= 0.0f) {
                EXPECT_EQ(c[3], 0.0f) << gap << " " << v << ": below the step";
            }
            (void)table.anyVisible(v, 1.0f);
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

TEST(Sampler, TrilinearAgreesWithOpenVdbBoxSampler)
{
    // the renderer's trilinear reconstruction against OpenVDB's BoxSampler, on a sparse grid with
    // leaf borders, inactive background and negative coordinates, for scalars and vectors
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> val(-2.0f, 3.0f), pos(-12.0f, 20.0f);
    auto f = openvdb::FloatGrid::create(0.25f);
    auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    auto fa = f->getAccessor();
    auto va = v->getAccessor();
    for (int k = -10; k < 18; ++k)
        for (int j = -10; j < 18; ++j)
            for (int i = -10; i < 18; ++i)
                if ((i * 7 + j * 3 + k) % 5 != 0) {
                    fa.setValue(openvdb::Coord(i, j, k), val(rng));
                    va.setValue(openvdb::Coord(i, j, k), openvdb::Vec3s(val(rng), val(rng), val(rng)));
                }
    render::Trilinear<openvdb::FloatGrid> tf(*f);
    render::Trilinear<openvdb::Vec3SGrid> tv(*v);
    for (int n = 0; n < 20000; ++n) {
        const openvdb::Vec3f p(pos(rng), pos(rng), pos(rng));
        const float want = openvdb::tools::BoxSampler::sample(f->tree(), openvdb::Vec3R(p));
        ASSERT_NEAR(tf(p[0], p[1], p[2]), want, 2e-6f * (1.0f + std::fabs(want))) << p;
        const openvdb::Vec3s wv = openvdb::tools::BoxSampler::sample(v->tree(), openvdb::Vec3R(p));
        const openvdb::Vec3s gv = tv(p[0], p[1], p[2]);
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(gv[c], wv[c], 2e-6f * (1.0f + std::fabs(wv[c]))) << p;
    }
}

TEST(Camera, PixelCentreRaysAreSymmetricAndSpanTheFieldOfView)
{
    // pinhole: the ray through (x + 0.5, y + 0.5) makes the angle atan(s tan(fov/2)) with the
    // view axis, s = 1 - (2y + 1)/H vertically; the centre of an odd image is the view axis, and
    // pixels mirrored through the centre have mirrored rays
    render::CameraOptions o;
    o.width = 33;
    o.height = 21;
    o.fov = 40.0;
    o.eye = glm::dvec3(3, -4, 5);
    o.lookat = glm::dvec3(1, 2, -1);
    o.up = glm::dvec3(0, 0, 1);
    const render::Camera cam(o, glm::dvec3(-1), glm::dvec3(1), glm::dvec3(0, 0, 1));
    const glm::dvec3 fwd = glm::normalize(*o.lookat - *o.eye);
    const auto centre = cam.ray(16.5, 10.5);
    EXPECT_NEAR(glm::length(centre.dir - fwd), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(centre.origin - *o.eye), 0.0, 1e-12);
    const double tanHalf = std::tan(20.0 * M_PI / 180.0), aspect = 33.0 / 21.0;
    for (int y = 0; y < 21; ++y)
        for (int x = 0; x < 33; ++x) {
            const auto r = cam.ray(x + 0.5, y + 0.5);
            EXPECT_NEAR(glm::length(r.dir), 1.0, 1e-12);
            // the ray in camera coordinates: (dot right, dot up) / dot forward
            const double depth = glm::dot(r.dir, cam.forward());
            const glm::dvec3 right = glm::normalize(glm::cross(cam.forward(), cam.up()));
            const double sx = glm::dot(r.dir, right) / depth / (tanHalf * aspect), sy = glm::dot(r.dir, cam.up()) / depth / tanHalf;
            EXPECT_NEAR(sx, (2.0 * x + 1.0) / 33.0 - 1.0, 1e-12);
            EXPECT_NEAR(sy, 1.0 - (2.0 * y + 1.0) / 21.0, 1e-12);
            const auto m = cam.ray(33 - x - 0.5, 21 - y - 0.5); // the mirrored pixel's centre
            EXPECT_NEAR(glm::length(0.5 * (r.dir + m.dir) / glm::dot(0.5 * (r.dir + m.dir), fwd) - fwd), 0.0, 1e-12);
        }
    // the edges of the frame (not pixel centres) are at +-fov/2 vertically
    EXPECT_NEAR(std::acos(glm::dot(cam.ray(16.5, 0.0).dir, fwd)) * 180.0 / M_PI, 20.0, 1e-9);
    EXPECT_NEAR(glm::dot(cam.up(), *o.up), std::sqrt(1.0 - std::pow(glm::dot(fwd, *o.up), 2)), 1e-12);
}

TEST(Camera, RowRaysAreThePixelsOwnRaysBitForBit)
{
    // the marcher sets up a tile row's rays with rowRays: they must be ray()'s, to the bit, for
    // a pinhole and an orthographic camera, any row and any run of pixels
    for (bool ortho : {false, true}) {
        render::CameraOptions o;
        o.width = 37;
        o.height = 23;
        o.fov = 51.0;
        o.orthographic = ortho;
        o.eye = glm::dvec3(3.3, -4.1, 5.7);
        o.lookat = glm::dvec3(0.9, 2.2, -1.3);
        o.up = glm::dvec3(0.1, 0, 1);
        const render::Camera cam(o, glm::dvec3(-1), glm::dvec3(1), glm::dvec3(0, 0, 1));
        for (int y : {0, 7, 22})
            for (int x0 : {0, 5, 21}) {
                render::Ray rays[16];
                cam.rowRays(x0 + 0.5, y + 0.5, 16, rays);
                for (int i = 0; i < 16; ++i) {
                    const auto r = cam.ray(x0 + i + 0.5, y + 0.5);
                    for (int a = 0; a < 3; ++a) {
                        ASSERT_EQ(rays[i].origin[a], r.origin[a]) << ortho << " " << x0 + i << "," << y;
                        ASSERT_EQ(rays[i].dir[a], r.dir[a]) << ortho << " " << x0 + i << "," << y;
                    }
                }
            }
    }
}

TEST(Camera, ZeroOrParallelUpIsBadUsage)
{
    render::CameraOptions o;
    o.up = glm::dvec3(0.0);
    EXPECT_THROW(render::Camera(o, glm::dvec3(-1), glm::dvec3(1), glm::dvec3(0, 1, 0)), UsageError);
    o.up = glm::dvec3(0, 0, 2);
    o.eye = glm::dvec3(0, 0, 10);
    o.lookat = glm::dvec3(0, 0, 0);
    EXPECT_THROW(render::Camera(o, glm::dvec3(-1), glm::dvec3(1), glm::dvec3(0, 1, 0)), UsageError);
    o.up = glm::dvec3(0, 1, 0);
    const render::Camera ok(o, glm::dvec3(-1), glm::dvec3(1), glm::dvec3(0, 1, 0));
    for (int c = 0; c < 3; ++c) EXPECT_TRUE(std::isfinite(ok.ray(10.5, 20.5).dir[c]));
}

TEST(Camera, NamedViewsLookFromThatSideOfTheSubject)
{
    // RAS+: the eye of `left` is at -x from the centre, of `anterior` at +y, ...; side views have
    // superior (+z) up on screen, top and bottom views have anterior (+y) up
    const glm::dvec3 lo(-10, -20, -5), hi(30, 40, 15), centre = 0.5 * (lo + hi);
    for (auto v : render::allViews()) {
        render::CameraOptions o;
        o.view = v;
        o.elevation = 0;
        const render::Camera cam(o, lo, hi, glm::dvec3(0, 1, 0), /*anatomical=*/true);
        const glm::dvec3 toEye = glm::normalize(cam.eye() - centre);
        EXPECT_NEAR(glm::dot(toEye, render::viewEyeDirection(v)), 1.0, 1e-12) << render::viewName(v);
        EXPECT_NEAR(glm::dot(cam.up(), render::viewUp(v)), 1.0, 1e-12) << render::viewName(v);
        EXPECT_EQ(cam.viewLabel(), render::viewName(v));
        EXPECT_EQ(render::parseView(render::viewName(v)), v);
    }
    EXPECT_NEAR(glm::length(render::viewEyeDirection(render::View::Left) - glm::dvec3(-1, 0, 0)), 0.0, 0.0);
    EXPECT_NEAR(glm::length(render::viewEyeDirection(render::View::Anterior) - glm::dvec3(0, 1, 0)), 0.0, 0.0);
    EXPECT_THROW(render::parseView("front"), UsageError);
    // the default camera of an anatomical frame is the left view; a named view without one is refused
    render::CameraOptions d;
    d.elevation = 0;
    const render::Camera def(d, lo, hi, glm::dvec3(0, 1, 0), true);
    EXPECT_EQ(def.viewLabel(), "left");
    EXPECT_LT(def.eye().x, lo.x);
    d.view = render::View::Left;
    EXPECT_THROW(render::Camera(d, lo, hi, glm::dvec3(0, 1, 0), false), UsageError);
}

TEST(Scene, SharesOwnershipOfTheStackItReads)
{
    const auto vol = grids::sample(grids::sphere(), {24, 24, 24});
    auto st = std::make_shared<const stack::Stack>(prepStack(vol, 2));
    const std::weak_ptr<const stack::Stack> watch = st;
    render::RenderOptions ro;
    ro.model = shading::Model::Lit;
    const auto tf = render::TransferFunction::preset("auto", frameOf(*st));
    const render::Scene scene(st, tf, ro);
    const auto before = render::render(scene, render::cameraFor(scene, smallCamera(32)), ro);
    st.reset(); // the caller lets go: the scene keeps the stack alive
    EXPECT_FALSE(watch.expired());
    const auto after = render::render(scene, render::cameraFor(scene, smallCamera(32)), ro);
    EXPECT_EQ(maxDiff(before, after), 0.0);
    EXPECT_THROW(render::Scene(nullptr, tf, ro), Error);
}

TEST(Scene, LitAndToonReadTheLevelTheSceneWasBuiltForAndNoOther)
{
    // a scene built for lit or toon packs the level it shades with (the sampler itself is held
    // to the level's tree in test_marcher); one built for exaggerated shading holds level 0
    // first, so lit at level 0 reads it there too; any other pairing is refused, never misread
    const auto s = std::make_shared<const stack::Stack>(prepStack(grids::sample(grids::marschnerLobb(), {40, 40, 40}), 3));
    const auto tf = render::TransferFunction::preset("auto", frameOf(*s));
    render::RenderOptions ex, none, lit0;
    ex.model = shading::Model::Exaggerated;
    none.model = shading::Model::None;
    lit0.model = shading::Model::Lit;
    const render::Scene e(s, tf, ex), n(s, tf, none), l0(s, tf, lit0);
    ASSERT_EQ(e.normals().levels, 3);
    ASSERT_EQ(l0.normals().levels, 1);
    EXPECT_EQ(n.normals().levels, 0) << "a scene for unshaded rendering packs no normals";
    const auto cam = render::cameraFor(e, smallCamera(64));
    const auto fromLit = render::render(l0, cam, lit0);
    EXPECT_LT(maxDiff(render::render(e, cam, lit0), fromLit), 1e-6) << "the exaggerated scene's level 0";
    double alpha = 0;
    for (size_t i = 3; i < fromLit.rgba.size(); i += 4) alpha += fromLit.rgba[i];
    EXPECT_GT(alpha, 10.0) << "the scene is seen";
    EXPECT_THROW(render::render(n, cam, lit0), Error) << "no pack";
    for (const auto model : {shading::Model::Lit, shading::Model::Toon})
        for (int level = 1; level < 3; ++level) {
            render::RenderOptions o;
            o.model = model;
            o.level = level;
            const render::Scene a(s, tf, o);
            ASSERT_EQ(a.normals().firstLevel, level);
            const auto img = render::render(a, cam, o);
            EXPECT_GT(maxDiff(img, fromLit), 1e-3) << "level " << level << " is not level 0";
            EXPECT_THROW(render::render(e, cam, o), Error) << "the exaggerated scene does not begin with level " << level;
            render::RenderOptions one = o;
            one.model = shading::Model::Exaggerated;
            one.levels = one.shade.levels = 1;
            EXPECT_THROW(render::render(a, cam, one), Error) << "level " << level << " taken for level 0";
        }
}
