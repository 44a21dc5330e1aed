// exshade tests: the distributed prep and render under mpirun (distributed/prep.h, render.h), on
// this one machine (--oversubscribe, as root in CI --allow-run-as-root).
// Prep: at 1, 2, 3 and 4 ranks (1 and 3 under ASan: rankCounts), on an analytic
// scene whose k-d parts cut through its surface and on Colin27, the partitioned stack reads as
// the one-process stack at --coarse-bound 0 bit for bit (density and every level); more parts
// than ranks too. A rank that fails (rank 1 alone is given a memory limit its parts exceed)
// stops every rank: exit status 1, one error line naming the rank and the problem, no manifest
// and no parts folder; a missing input fails on rank 0 alike. Without mpirun --parts runs the
// same path in one process.
// Render: at 1 to 4 ranks (as above), on the same scenes in 4 and 5 parts, and on sparse blobs in cubes most
// of which hold nothing, from two views, the EXR (colour,
// term layers, depth and normals) is the one-process render's to float rounding with
// --termination 1, and with the default termination within the bounds docs/SCALING.md states,
// checked per pixel against the one-process frame's sums: colour within 1 - A, depth behind by at
// most (1 - A) / A of the ray's chord, the normal within 2 (1 - A) / |N| of the sum's length |N|.
// A rank missing its part, more ranks than parts, or a stack that is not partitioned stops every
// rank with one error line and no image.
#include "image/image_io.h"
#include "io/vdb_file.h"
#include "io/vdb_write.h"
#include "render/renderer.h"
#include "stack/parts.h"
#include "stack/stack_file.h"
#include "support/testing.h"
#include "tools/exshade-render/render_tool.h"
#include <gtest/gtest.h>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <vector>

using namespace exshade;
namespace fs = std::filesystem;

namespace {

std::string dir()
{
    static const std::string d = tst::tempDir("distributed");
    return d;
}

std::string mpirun(int ranks)
{
    return "mpirun --allow-run-as-root --oversubscribe --mca btl self,vader -n " + std::to_string(ranks) + " ";
}

std::string torus()
{
    const std::string out = dir() + "/torus.nii";
    if (!tst::exists(out)) {
        std::string log;
        EXPECT_EQ(tst::run(std::string(EXSHADE_SCENES) + " torus -o " + out + " --size 56,48,40 --format nii", &log), 0) << log;
    }
    return out;
}

/// Lines of `s` that are not mpirun's own (its banners start with '-' or are indented text of them).
int errorLines(const std::string& s, const std::string& prefix)
{
    int n = 0;
    size_t at = 0;
    while ((at = s.find(prefix, at)) != std::string::npos) {
        ++n;
        at += prefix.size();
    }
    return n;
}

/// The rank counts a case runs at: 1 to 4; under AddressSanitizer, where each run takes ten
/// times as long, 1 and 3 (the one-rank case and an uneven split; the release suite runs all four).
std::vector<int> rankCounts()
{
#if defined(__SANITIZE_ADDRESS__) // GCC's mark; clang's is __has_feature
    return {1, 3};
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
    return {1, 3};
#else
    return {1, 2, 3, 4};
#endif
#else
    return {1, 2, 3, 4};
#endif
}

void expectSameStack(const std::string& a, const std::string& b, const std::string& what)
{
    const stack::Stack x = stack::readStack(a), y = stack::readStack(b);
    EXPECT_EQ(tst::gridDifference(*x.density, *y.density), "") << what << ": density";
    ASSERT_EQ(x.levels.size(), y.levels.size()) << what;
    for (size_t i = 0; i < x.levels.size(); ++i)
        EXPECT_EQ(tst::gridDifference(*x.levels[i], *y.levels[i]), "") << what << ": level " << i;
    EXPECT_EQ(x.info.scale, y.info.scale) << what;
    EXPECT_EQ(x.info.thresholdLo, y.info.thresholdLo) << what;
}

void expectSameAcrossRanks(const std::string& input, const std::string& name)
{
    const std::string whole = dir() + "/" + name + "-whole.vdb";
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + input + " -o " + whole + " --coarse-bound 0 --quiet", &log), 0) << log;
    for (const int ranks : rankCounts()) {
        const std::string out = dir() + "/" + name + "-" + std::to_string(ranks) + ".vdb";
        ASSERT_EQ(tst::run(mpirun(ranks) + tst::bin("exshade-prep") + " " + input + " -o " + out, &log), 0) << log;
        EXPECT_NE(log.find("(" + std::to_string(ranks) + " parts in " + stack::partsFolderName(out) + "/, " +
                           std::to_string(ranks) + " rank(s))"), std::string::npos) << log;
        EXPECT_EQ(errorLines(log, "exshade-prep: " + input), 1) << "rank 0 alone prints\n" << log;
        expectSameStack(whole, out, name + ", " + std::to_string(ranks) + " rank(s)");
    }
    // more parts than ranks, and --parts in one process
    const std::string more = dir() + "/" + name + "-more.vdb", one = dir() + "/" + name + "-one.vdb";
    ASSERT_EQ(tst::run(mpirun(2) + tst::bin("exshade-prep") + " " + input + " -o " + more + " --parts 5 --quiet", &log), 0) << log;
    expectSameStack(whole, more, name + ", 5 parts on 2 ranks");
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + input + " -o " + one + " --parts 3 --quiet", &log), 0) << log;
    expectSameStack(whole, one, name + ", 3 parts in one process");
}

} // namespace

TEST(DistributedPrep, AnalyticSceneMatchesTheOneProcessStackAtAnyRankCount)
{
    expectSameAcrossRanks(torus(), "torus");
}

TEST(DistributedPrep, Colin27MatchesTheOneProcessStackAtAnyRankCount)
{
    expectSameAcrossRanks("/usr/share/mricron/templates/ch2bet.nii.gz", "colin27"); // mricron-data
}

TEST(DistributedPrep, MergeJoinsThePartsIntoTheWholeStack)
{
    const std::string in = torus(), whole = dir() + "/merge-whole.vdb", parts = dir() + "/merge-parts.vdb",
                      merged = dir() + "/merged.vdb";
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + in + " -o " + whole + " --coarse-bound 0 --quiet", &log), 0) << log;
    ASSERT_EQ(tst::run(mpirun(2) + tst::bin("exshade-prep") + " " + in + " -o " + parts + " --parts 3 --quiet", &log), 0) << log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " --merge " + parts + " -o " + merged, &log), 0) << log;
    EXPECT_NE(log.find("(3 parts) -> " + merged), std::string::npos) << log;
    EXPECT_FALSE(stack::readManifest(merged)) << "one stack file";
    expectSameStack(whole, merged, "merged");
    // a stack that is not partitioned, and an option of the prep, are bad usage
    EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " --merge " + whole + " -o " + dir() + "/m2.vdb", &log), 2) << log;
    EXPECT_NE(log.find("is not a partitioned stack"), std::string::npos) << log;
    EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " --merge " + parts + " -o " + dir() + "/m2.vdb --scale 2", &log), 2) << log;
    EXPECT_NE(log.find("--scale does not apply"), std::string::npos) << log;
    EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " --merge " + parts + " -o " + parts, &log), 2) << log;
    EXPECT_NE(log.find("is the partitioned stack itself"), std::string::npos) << log;
    EXPECT_TRUE(stack::readManifest(parts)) << "left as it was";
    EXPECT_FALSE(tst::exists(dir() + "/m2.vdb"));
}

TEST(DistributedPrep, AFailingRankStopsEveryRankWithOneErrorAndNoOutput)
{
    const std::string in = torus(), out = dir() + "/fail.vdb";
    std::string log;
    // rank 1 alone under a 1 MiB memory limit: its parts exceed it, rank 0's do not
    const std::string prep = tst::bin("exshade-prep") + " " + in + " -o " + out + " --parts 2 --quiet";
    const std::string cmd = "mpirun --allow-run-as-root --oversubscribe --mca btl self,vader -n 1 " + prep +
                            " : -n 1 env EXSHADE_MEMORY_LIMIT_MB=1 " + prep;
    EXPECT_NE(tst::run(cmd, &log), 0) << log;
    EXPECT_EQ(errorLines(log, "exshade-prep: error: "), 1) << log;
    EXPECT_NE(log.find("exshade-prep: error: rank 1: " + in + ": "), std::string::npos) << log;
    EXPECT_NE(log.find("MiB limit"), std::string::npos) << log;
    EXPECT_FALSE(tst::exists(out));
    for (const auto& e : fs::directory_iterator(dir()))
        EXPECT_EQ(e.path().filename().string().find("fail.parts"), std::string::npos) << e.path();
    // a missing input: rank 0 reads it, every rank stops
    EXPECT_NE(tst::run(mpirun(3) + tst::bin("exshade-prep") + " " + dir() + "/nothing.nii -o " + out + " --quiet", &log), 0);
    EXPECT_EQ(errorLines(log, "exshade-prep: error: "), 1) << log;
    EXPECT_NE(log.find("exshade-prep: error: rank 0: " + dir() + "/nothing.nii"), std::string::npos) << log;
    EXPECT_FALSE(tst::exists(out));
}

namespace {

/// exshade-render's arguments, as a vector for parse().
std::vector<std::string> words(const std::string& s)
{
    std::istringstream is(s);
    std::vector<std::string> w;
    for (std::string x; is >> x;) w.push_back(x);
    return w;
}

/// The one-process frame's raw sums (RenderOptions::sums) for the render arguments `args`.
image::Image oneProcessSums(const std::string& stackPath, const std::string& args)
{
    std::vector<std::string> w = words("exshade-render " + stackPath + " -o unused.exr " + args);
    std::vector<char*> argv;
    for (auto& x : w) argv.push_back(x.data());
    const tools::render::Cli cli = tools::render::parse(int(argv.size()), argv.data());
    auto st = std::make_shared<stack::Stack>(stack::readStack(stackPath, {false}));
    render::RenderOptions ro = tools::render::renderOptionsFor(cli, *st);
    ro.sums = true;
    ro.progress = false;
    const render::Scene scene(st, tools::render::transferFunctionFor(cli, *st), ro);
    return render::render(scene, render::cameraFor(scene, cli.camera), ro);
}

/// The world diagonal of the stack's density box: the longest chord a ray has through it.
double chordBound(const std::string& stackPath)
{
    const stack::Stack st = stack::readStack(stackPath, {false});
    const auto b = st.density->evalActiveVoxelBoundingBox();
    return (st.density->indexToWorld(b.max().asVec3d() + openvdb::Vec3d(1)) - st.density->indexToWorld(b.min().asVec3d())).length();
}

int channel(const image::ExrContents& e, const std::string& name)
{
    for (size_t c = 0; c < e.channels.size(); ++c)
        if (e.channels[c] == name) return int(c);
    ADD_FAILURE() << "no channel " << name;
    return 0;
}

void expectWithinBounds(const std::string& stackPath, const std::string& args, const image::ExrContents& d,
                        const std::string& what)
{
    const image::Image s = oneProcessSums(stackPath, args);
    const double A = 0.998, L = chordBound(stackPath); // the default termination
    ASSERT_EQ(d.width, s.width);
    ASSERT_EQ(d.height, s.height);
    const size_t nc = d.channels.size();
    const int rgba[4] = {channel(d, "R"), channel(d, "G"), channel(d, "B"), channel(d, "A")};
    const int Z = channel(d, "Z"), nxyz[3] = {channel(d, "N.X"), channel(d, "N.Y"), channel(d, "N.Z")};
    int beyond = 0, covered = 0;
    double worstColour = 0, worstDepth = 0;
    for (size_t i = 0; i < size_t(s.width) * size_t(s.height); ++i) {
        const float* px = &d.pixels[i * nc];
        const float As = s.rgba[i * 4 + 3];
        if (As > 0) ++covered;
        for (int c = 0; c < 4; ++c) { // colour: within 1 - A (a sample's colour is at most 1)
            const double e = std::fabs(double(px[rgba[c]]) - s.rgba[i * 4 + size_t(c)]);
            worstColour = std::max(worstColour, e);
            if (e > (1.0 - A) + 1e-5) ++beyond;
        }
        if (!(As > 0)) continue;
        // depth: behind the one-process depth by at most (1 - A) / A of the chord
        const double zs = s.depth[i] / As, dz = double(px[Z]) - zs;
        worstDepth = std::max(worstDepth, std::fabs(dz));
        if (dz < -1e-4 * (1 + zs) || dz > (1.0 - A) / A * L + 1e-4 * (1 + zs)) ++beyond;
        // the normal: within 2 (1 - A) / |N| of the one-process unit normal
        const openvdb::Vec3d N(s.normal[i * 3], s.normal[i * 3 + 1], s.normal[i * 3 + 2]);
        if (N.length() > 1e-3) {
            const openvdb::Vec3d nd(px[nxyz[0]], px[nxyz[1]], px[nxyz[2]]);
            if ((nd - N / N.length()).length() > 2 * (1.0 - A) / N.length() + 1e-4) ++beyond;
        }
    }
    EXPECT_GT(covered, 40) << what; // (1% of the 72 x 56 pixels)
    EXPECT_EQ(beyond, 0) << what << ": worst colour " << worstColour << ", worst depth " << worstDepth;
}

void expectRenderAcrossRanks(const std::string& input, const std::string& name, const std::string& partition)
{
    const std::string m = dir() + "/" + name + "-render.vdb";
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + input + " -o " + m + " " + partition + " --quiet", &log), 0) << log;
    const std::string views[] = {"", " --azimuth 137 --elevation -41"};
    for (const std::string& view : views) {
        const std::string common = " --res 72,56 --float --depth --normals" + view;
        const std::string exact = common + " --termination 1 --layers";
        const std::string one = dir() + "/" + name + "-one.exr";
        ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + m + " -o " + one + exact + " --quiet", &log), 0) << log;
        const auto o = image::readExr(one);
        for (const int ranks : rankCounts()) {
            const std::string what = name + ", " + std::to_string(ranks) + " rank(s)" + view;
            const std::string out = dir() + "/" + name + "-" + std::to_string(ranks) + ".exr";
            ASSERT_EQ(tst::run(mpirun(ranks) + tst::bin("exshade-render") + " " + m + " -o " + out + exact + " --quiet", &log), 0) << log;
            const auto d = image::readExr(out);
            ASSERT_EQ(d.channels, o.channels) << what;
            ASSERT_EQ(d.pixels.size(), o.pixels.size()) << what;
            double worst = 0; // to float rounding: relative to the value
            for (size_t i = 0; i < o.pixels.size(); ++i)
                worst = std::max(worst, std::fabs(double(d.pixels[i]) - o.pixels[i]) / (1.0 + std::fabs(o.pixels[i])));
            EXPECT_LT(worst, 2e-6) << what << ", --termination 1";
            // the default termination: within the bounds, against the one-process frame's sums
            ASSERT_EQ(tst::run(mpirun(ranks) + tst::bin("exshade-render") + " " + m + " -o " + out + common + " --quiet", &log), 0) << log;
            expectWithinBounds(m, common, image::readExr(out), what);
        }
    }
}

} // namespace

TEST(DistributedRender, AnalyticSceneMatchesTheOneProcessImageAtAnyRankCount)
{
    expectRenderAcrossRanks(torus(), "torus", "--parts 5");
}

TEST(DistributedRender, SparseBlobsInCubesMostlyEmptyMatchTheOneProcessImage)
{
    const std::string in = dir() + "/blobs.vdb";
    std::string log;
    ASSERT_EQ(tst::run(std::string(EXSHADE_SCENES) + " sparse-blobs -o " + in + " --size 96,96,96", &log), 0) << log;
    expectRenderAcrossRanks(in, "blobs", "--part-size 16");
    // the case it is for: parts with nothing stored, which tile the bounds with the others
    const std::string m = dir() + "/blobs-render.vdb";
    const auto manifest = stack::readManifest(m);
    ASSERT_TRUE(manifest);
    int empty = 0;
    for (size_t i = 0; i < manifest->parts.size(); ++i) empty += stack::readPart(m, *manifest, i).density->activeVoxelCount() == 0;
    EXPECT_GT(empty, 10) << manifest->parts.size() << " parts";
}

TEST(DistributedRender, Colin27MatchesTheOneProcessImageAtAnyRankCount)
{
    expectRenderAcrossRanks("/usr/share/mricron/templates/ch2bet.nii.gz", "colin27", "--parts 4"); // mricron-data
}

TEST(DistributedRender, AFailingRankStopsEveryRankWithOneErrorAndNoImage)
{
    const std::string m = dir() + "/render-fail.vdb", out = dir() + "/render-fail.exr";
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + torus() + " -o " + m + " --parts 2 --quiet", &log), 0) << log;
    // more ranks than parts
    EXPECT_EQ(tst::run(mpirun(3) + tst::bin("exshade-render") + " " + m + " -o " + out + " --quiet", &log), 2) << log;
    EXPECT_EQ(errorLines(log, "exshade-render: error: "), 1) << log;
    EXPECT_NE(log.find("run at most 2 ranks"), std::string::npos) << log;
    // a stack that is not partitioned
    const std::string whole = dir() + "/render-whole.vdb";
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + torus() + " -o " + whole + " --quiet", &log), 0) << log;
    EXPECT_EQ(tst::run(mpirun(2) + tst::bin("exshade-render") + " " + whole + " -o " + out + " --quiet", &log), 2) << log;
    EXPECT_EQ(errorLines(log, "exshade-render: error: "), 1) << log;
    EXPECT_NE(log.find("not a partitioned stack"), std::string::npos) << log;
    // a manifest without the parts' active boxes (written by an exshade before it recorded them)
    {
        const auto meta = io::readVdbMetadata(m).metadata;
        openvdb::MetaMap without = *meta;
        without.removeMeta("exshade_part_1_density_min");
        io::writeVdbAtomically(m, openvdb::GridCPtrVec{}, without);
        EXPECT_EQ(tst::run(mpirun(2) + tst::bin("exshade-render") + " " + m + " -o " + out + " --quiet", &log), 1) << log;
        EXPECT_EQ(errorLines(log, "exshade-render: error: "), 1) << log;
        EXPECT_NE(log.find("re-make the stack with exshade-prep"), std::string::npos) << log;
        EXPECT_FALSE(tst::exists(out));
        io::writeVdbAtomically(m, openvdb::GridCPtrVec{}, *meta);
    }
    // rank 1's part is missing: every rank stops, rank 0 names rank 1 and the part
    const std::string part = dir() + "/" + stack::partFileName(m, 1);
    ASSERT_TRUE(tst::exists(part));
    fs::remove(part);
    EXPECT_EQ(tst::run(mpirun(2) + tst::bin("exshade-render") + " " + m + " -o " + out + " --preview " + dir() +
                           "/render-fail.png --quiet", &log), 1) << log;
    EXPECT_EQ(errorLines(log, "exshade-render: error: "), 1) << log;
    EXPECT_NE(log.find("exshade-render: error: rank 1: " + m + ": part 1 ("), std::string::npos) << log;
    EXPECT_FALSE(tst::exists(out));
    EXPECT_FALSE(tst::exists(dir() + "/render-fail.png"));
}
