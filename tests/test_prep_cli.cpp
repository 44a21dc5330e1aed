// exshade-prep end to end: every input format, and every kind of bad input.
#include "support/testing.h"
#include <gtest/gtest.h>
#include <fstream>

using namespace exshade;

namespace {

std::string dir()
{
    static const std::string d = tst::tempDir("prepcli");
    return d;
}

std::string scene(const std::string& name, const std::string& format, const std::string& size = "40,40,40")
{
    const std::string out = dir() + "/" + name + "." + format;
    if (!tst::exists(out)) {
        std::string log;
        const int rc = tst::run(std::string(EXSHADE_SCENES) + " " + name + " -o " + out + " --size " + size +
                                        " --format " + format, &log);
        EXPECT_EQ(rc, 0) << log;
    }
    return out;
}

int countLines(const std::string& s)
{
    int n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

/// Runs exshade-prep expecting failure: exit status, one "exshade-prep: error:" line naming
/// `mention`, and no output file.
void expectFailure(const std::string& args, const std::string& output, const std::string& mention, int status = 1)
{
    std::string log;
    const int rc = tst::run(tst::bin("exshade-prep") + " " + args + " -o " + output + " --quiet", &log);
    EXPECT_EQ(rc, status) << log;
    EXPECT_EQ(countLines(log), 1) << log;
    EXPECT_EQ(log.rfind("exshade-prep: error: ", 0), 0u) << log;
    EXPECT_NE(log.find(mention), std::string::npos) << log;
    EXPECT_FALSE(tst::exists(output)) << output;
    std::string leftovers;
    tst::run("ls " + dir() + " | grep -c tmp- || true", &leftovers);
    EXPECT_EQ(leftovers, "0\n") << "temporary files left behind";
}

} // namespace

TEST(PrepCli, EveryFormatMakesAStackThatVdbPrintReads)
{
    const std::string raw = scene("torus", "raw");
    const struct { std::string input, extra; } cases[] = {
        {scene("torus", "nii"), ""},
        {scene("torus", "nrrd"), ""},
        {raw, "--dims 40,40,40 --type f32 --spacing 0.05,0.05,0.05"},
        {scene("torus", "vdb"), "--estimator lr4d --filter gaussian --levels 3 --half"},
    };
    for (const auto& c : cases) {
        const std::string out = c.input + ".stack.vdb";
        std::string log;
        const int rc = tst::run(tst::bin("exshade-prep") + " " + c.input + " " + c.extra + " -o " + out, &log);
        ASSERT_EQ(rc, 0) << log;
        EXPECT_NE(log.find("normal level"), std::string::npos) << log;
        std::string listing;
        ASSERT_EQ(tst::run("vdb_print -l " + out, &listing), 0) << listing;
        for (const char* grid : {"density", "normal_level_0", "normal_level_1", "normal_level_2"})
            EXPECT_NE(listing.find(grid), std::string::npos) << c.input << ": " << grid;
        EXPECT_EQ(listing.find("gradient"), std::string::npos) << c.input << ": the gradient is stored on request only";
        EXPECT_NE(listing.find("exshade_format_version: 2"), std::string::npos) << listing;
    }
}

TEST(PrepCli, HelpListsEveryOptionWithItsDefault)
{
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " --help", &log), 0);
    for (const char* opt : {"--estimator", "--filter", "--levels", "--scale", "--range-sigma", "--threshold",
                            "--threads", "--half", "--verbose", "--quiet", "--dims", "--type", "--offset",
                            "--endian", "--up", "--spacing", "--window", "--grid"})
        EXPECT_NE(log.find(opt), std::string::npos) << opt;
    EXPECT_NE(log.find("default: bspline"), std::string::npos);
    EXPECT_NE(log.find("default: bilateral"), std::string::npos);
}

TEST(PrepCli, VerbosePrintsStageTimesAndPeakMemory)
{
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + scene("sphere", "nii") + " -o " + dir() + "/v.vdb --verbose", &log), 0);
    EXPECT_NE(log.find("time gradient"), std::string::npos) << log;
    EXPECT_NE(log.find("peak memory"), std::string::npos) << log;
}

TEST(PrepCli, TruncatedFileFails)
{
    const std::string nii = scene("sphere", "nii", "24,24,24");
    const std::string cut = dir() + "/cut.nii";
    tst::run("head -c 20000 " + nii + " > " + cut);
    expectFailure(cut, dir() + "/cut.vdb", "cut.nii");
}

TEST(PrepCli, UnknownVoxelTypeFails)
{
    // patch the NIfTI header's datatype (offset 70) to 32 = complex64, bitpix (72) to 64
    const std::string nii = scene("sphere", "nii", "24,24,24");
    const std::string bad = dir() + "/complex.nii";
    tst::run("cp " + nii + " " + bad);
    {
        std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
        const int16_t dt = 32, bp = 64;
        f.seekp(70);
        f.write(reinterpret_cast<const char*>(&dt), 2);
        f.write(reinterpret_cast<const char*>(&bp), 2);
    }
    expectFailure(bad, dir() + "/complex.vdb", "unsupported NIfTI voxel type");
    expectFailure(scene("sphere", "raw", "24,24,24") + " --dims 24,24,24 --type u12", dir() + "/t.vdb", "--type", 2);
}

TEST(PrepCli, DimsThatDoNotMatchTheFileSizeFail)
{
    expectFailure(scene("sphere", "raw", "24,24,24") + " --dims 24,24,25 --type f32", dir() + "/dims.vdb", "bytes");
}

TEST(PrepCli, NaNVoxelsFail)
{
    const std::string raw = dir() + "/nan.raw";
    {
        std::ofstream f(raw, std::ios::binary);
        for (int i = 0; i < 512; ++i) {
            const float v = i == 100 ? NAN : float(i % 8);
            f.write(reinterpret_cast<const char*>(&v), 4);
        }
    }
    expectFailure(raw + " --dims 8,8,8 --type f32", dir() + "/nan.vdb", "NaN");
}

TEST(PrepCli, MissingGridNameFails)
{
    expectFailure(scene("torus", "vdb") + " --grid temperature", dir() + "/grid.vdb", "no grid named 'temperature'");
}

TEST(PrepCli, UnwritableOutputFails)
{
    const std::string input = scene("sphere", "nii", "24,24,24");
    expectFailure(input, dir() + "/no/such/dir/out.vdb", "out.vdb");
    const std::string asDir = dir() + "/isadir.vdb";
    tst::run("mkdir -p " + asDir);
    std::string log;
    const int rc = tst::run(tst::bin("exshade-prep") + " " + input + " -o " + asDir + " --quiet", &log);
    EXPECT_EQ(rc, 1) << log;
    EXPECT_EQ(countLines(log), 1) << log;
    std::string left;
    tst::run("ls " + dir() + " | grep -c tmp- || true", &left);
    EXPECT_EQ(left, "0\n");
}

TEST(PrepCli, BadUsageExitsTwo)
{
    std::string log;
    EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " a.nii -o b.vdb --levels 0", &log), 2) << log;
    EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " a.nii -o b.vdb --scale 1x", &log), 2) << log;
    EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " a.nii", &log), 2) << log;
    EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " a.nii -o b.vdb --bogus", &log), 2) << log;
}

TEST(PrepCli, OptionsThatDoNotApplyToTheInputAreBadUsage)
{
    const std::string nii = scene("sphere", "nii", "24,24,24"), nrrd = scene("sphere", "nrrd", "24,24,24"),
                      vdb = scene("sphere", "vdb", "24,24,24");
    expectFailure(nii + " --grid density", dir() + "/na1.vdb", "--grid", 2);
    expectFailure(nrrd + " --type u16", dir() + "/na2.vdb", "--type", 2);
    expectFailure(nii + " --offset 62", dir() + "/na3.vdb", "--offset", 2);
    expectFailure(nrrd + " --endian big", dir() + "/na4.vdb", "--endian", 2);
    expectFailure(vdb + " --spacing 1,1,2", dir() + "/na5.vdb", "--spacing", 2);
    expectFailure(nii + " --up 0,0,1", dir() + "/na6.vdb", "--up", 2);
}

TEST(PrepCli, RawUpIsRecordedInTheStack)
{
    const std::string raw = scene("sphere", "raw", "24,24,24"), out = dir() + "/up.vdb";
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + raw + " --dims 24,24,24 --type f32 --up 0,0,3 -o " + out + " --quiet",
                       &log), 0) << log;
    std::string listing;
    ASSERT_EQ(tst::run("vdb_print -l " + out, &listing), 0) << listing;
    EXPECT_NE(listing.find("exshade_up: [0, 0, 1]"), std::string::npos) << listing;
}

TEST(PrepCli, TheWorldFrameIsReported)
{
    std::string log;
    const std::string nii = scene("sphere", "nii", "24,24,24");
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + nii + " -o " + dir() + "/frame.vdb", &log), 0) << log;
    EXPECT_NE(log.find("world frame"), std::string::npos) << log;
}

TEST(PrepCli, APartitionedStackRendersAndInspectsAsTheWholeStack)
{
    // the whole stack at the precision and resolution of a partitioned one: --coarse-bound 0
    const std::string in = scene("torus", "nii");
    const std::string whole = dir() + "/whole.vdb", parts = dir() + "/parted.vdb";
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + in + " -o " + whole + " --coarse-bound 0 --quiet", &log), 0) << log;
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + in + " -o " + parts + " --part-size 16", &log), 0) << log;
    EXPECT_NE(log.find("parts in parted.parts/"), std::string::npos) << log;
    for (const std::string& s : {whole, parts}) {
        ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + s + " -o " + s + ".exr --preview " + s + ".png --res 48,48 "
                           "--shading exaggerated --quiet", &log), 0) << log;
    }
    std::string a, b;
    ASSERT_EQ(tst::run("cmp " + whole + ".png " + parts + ".png && echo same", &a), 0) << a;
    EXPECT_EQ(a, "same\n");
    ASSERT_EQ(tst::run(tst::bin("exshade-inspect") + " " + parts + " --check --no-histogram", &b), 0) << b;
    EXPECT_NE(b.find("partitioned: "), std::string::npos) << b;
    EXPECT_NE(b.find("check: ok"), std::string::npos) << b;
    ASSERT_EQ(tst::run(tst::bin("exshade-inspect") + " " + parts + " --slice normal_level_1:z:20 -o " + dir() + "/sl.png", &b), 0) << b;
    // a part gone: one error line naming the manifest and the part, no image
    ASSERT_EQ(tst::run("rm " + dir() + "/parted.parts/part-00002.vdb", &b), 0) << b;
    const int rc = tst::run(tst::bin("exshade-render") + " " + parts + " -o " + dir() + "/gone.exr --res 48,48", &log);
    EXPECT_EQ(rc, 1) << log;
    EXPECT_EQ(countLines(log), 1) << log;
    EXPECT_NE(log.find(parts), std::string::npos) << log;
    EXPECT_NE(log.find("part 2 (parted.parts/part-00002.vdb)"), std::string::npos) << log;
    EXPECT_FALSE(tst::exists(dir() + "/gone.exr"));
    // bad part sizes are bad usage
    expectFailure(in + " --part-size 12", dir() + "/p12.vdb", "--part-size must be a positive multiple of 8", 2);
    expectFailure(in + " --part-size 16 --full-resolution", dir() + "/pf.vdb", "--part-size and --full-resolution", 2);
}
