// The renderer's invariants (skipping, threads, step, termination, lighting), the EXR writer, the
// transfer function, the sampler, the camera and the Scene.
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

TEST(Png, AnEncoderReusedAcrossFramesWritesWhatAFreshOneWrites)
{
    // ImageEncoder keeps its planes and bytes from frame to frame: a smaller frame after a larger
    // one, or one without a layer after one with it, must not carry anything over
    const auto frame = [](int w, int h, float shift, bool depth) {
        image::Image img;
        img.width = w;
        img.height = h;
        img.rgba.resize(size_t(w) * h * 4);
        for (size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = float((i * 37 + size_t(shift * 100)) % 101) / 100.0f;
        if (depth) img.depth.assign(size_t(w) * h, 3.5f + shift);
        return img;
    };
    image::ImageEncoder reused;
    image::ExrOptions withDepth;
    withDepth.depth = true;
    withDepth.attributes["k"] = "v";
    const image::Image big = frame(64, 48, 0.0f, true), small = frame(20, 30, 0.3f, false);
    EXPECT_EQ(reused.exr(big, withDepth, "a.exr"), image::encodeExr(big, withDepth, "a.exr"));
    EXPECT_EQ(reused.png(big, {0.2f, 0.3f, 0.4f}, "a.png"), image::encodePng(big, {0.2f, 0.3f, 0.4f}, "a.png"));
    EXPECT_EQ(reused.exr(small, {}, "b.exr"), image::encodeExr(small, {}, "b.exr"));
    EXPECT_EQ(reused.png(small, {1, 1, 1}, "b.png"), image::encodePng(small, {1, 1, 1}, "b.png"));
}

TEST(Png, AnImageLibpngRefusesIsOneErrorNamingTheFile)
{
    image::Image empty; // 0 x 0: libpng's own check refuses it, through its error jump
    try {
        image::encodePng(empty, {0, 0, 0}, "/some/where/p.png");
        FAIL() << "a 0x0 PNG was encoded";
    } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find("/some/where/p.png"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("cannot write PNG"), std::string::npos) << e.what();
    }
}

TEST(Png, TheEightBitCodeIsTheRoundedSrgbOfTheValue)
{
    // linearToSrgb8 finds a code among its thresholds instead of computing a pow: it must give
    // lround(linearToSrgb(x) * 255) for every float. Checked on every float within 2048 ulps of
    // each code's boundary (where a threshold could be off), on a stride over [0, 1.5], and at
    // the edges (every float in [0, 1] was checked once by an exhaustive run)
    const auto code = [](float x) { return int(std::lround(image::linearToSrgb(x) * 255.0f)); };
    int checked = 0;
    for (int k = 1; k <= 255; ++k) {
        const double sv = (k - 0.5) / 255.0;
        const float edge = float(sv <= 0.04045 ? sv / 12.92 : std::pow((sv + 0.055) / 1.055, 2.4));
        float x = edge;
        for (int i = 0; i < 2048; ++i) x = std::nextafter(x, 0.0f);
        for (int i = 0; i < 4096; ++i, x = std::nextafter(x, 2.0f), ++checked)
            ASSERT_EQ(int(image::linearToSrgb8(x)), code(x)) << "x = " << x << " near code " << k;
    }
    for (float x = 0.0f; x < 1.5f; x += 1.0f / 65521.0f, ++checked) ASSERT_EQ(int(image::linearToSrgb8(x)), code(x)) << x;
    for (float x : {-1.0f, -0.0f, 0.0f, 1.0f, 2.0f, 1e30f, INFINITY, -INFINITY}) EXPECT_EQ(int(image::linearToSrgb8(x)), code(x)) << x;
    EXPECT_EQ(int(image::linearToSrgb8(NAN)), 0); // a NaN is black, not white
    EXPECT_GT(checked, 1000000);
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

