// exshade-inspect end to end: facts of a known stack, --check against planted defects, corrupt
// files, --json against the text output, and slices.
#include "common/error.h"
#include "image/image_io.h"
#include "stack/stack_file.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <chrono>
#include <fstream>

using namespace exshade;

namespace {

std::string dir()
{
    static const std::string d = tst::tempDir("inspectcli");
    return d;
}

std::string goodStack()
{
    const std::string vdb = dir() + "/sphere.vdb", st = dir() + "/sphere.stack.vdb";
    if (!tst::exists(st)) {
        std::string log;
        EXPECT_EQ(tst::run(std::string(EXSHADE_SCENES) + " sphere -o " + vdb + " --size 32,32,32", &log), 0) << log;
        EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " " + vdb + " -o " + st + " --levels 3 --quiet", &log), 0) << log;
    }
    return st;
}

/// Rewrites the good stack with `edit` applied to its grids; returns the new file's path.
std::string plant(const std::string& name, const std::function<void(openvdb::GridPtrVec&)>& edit)
{
    const std::string out = dir() + "/" + name + ".vdb";
    tst::rewriteVdb(goodStack(), out, edit);
    return out;
}

openvdb::Vec3SGrid::Ptr level(openvdb::GridPtrVec& g, const std::string& name)
{
    for (auto& x : g)
        if (x->getName() == name) return openvdb::GridBase::grid<openvdb::Vec3SGrid>(x);
    return nullptr;
}

int inspect(const std::string& args, std::string* out)
{
    return tst::run(tst::bin("exshade-inspect") + " " + args, out);
}

} // namespace

TEST(InspectCli, ReportsTheFactsOfAKnownStack)
{
    std::string out;
    ASSERT_EQ(inspect(goodStack() + " --check", &out), 0) << out;
    for (const char* s : {"exshade stack, 4 grid(s)", "density  float  class fog volume", "normal_level_2  vec3s",
                          "vector type covariant normalize", "exshade_estimator: bspline", "exshade_filter: bilateral",
                          "mean angle to the previous level", "check: ok", "percentiles", "bytes per active voxel",
                          "half precision on disk"})
        EXPECT_NE(out.find(s), std::string::npos) << s << "\n" << out;
}

TEST(InspectCli, CheckCatchesEveryPlantedDefect)
{
    struct Case { std::string name, expect; std::function<void(openvdb::GridPtrVec&)> edit; };
    const Case cases[] = {
        {"missing", "'normal_level_1' is missing", tst::withoutGrid("normal_level_1")},
        {"nan", "NaN", [](openvdb::GridPtrVec& g) {
             auto l = level(g, "normal_level_2");
             l->tree().beginValueOn().setValue(openvdb::Vec3s(NAN, 0, 0));
         }},
        {"nonunit", "non-unit normals", [](openvdb::GridPtrVec& g) {
             auto l = level(g, "normal_level_1");
             l->tree().beginValueOn().setValue(openvdb::Vec3s(0.5f, 0, 0));
         }},
        {"transform", "transform other than the density's", [](openvdb::GridPtrVec& g) {
             auto l = level(g, "normal_level_0");
             l->setTransform(openvdb::math::Transform::createLinearTransform(0.123));
         }},
        {"class", "not fog volume", [](openvdb::GridPtrVec& g) {
             for (auto& x : g)
                 if (x->getName() == "density") x->setGridClass(openvdb::GRID_LEVEL_SET);
         }},
    };
    for (const auto& c : cases) {
        const std::string path = plant(c.name, c.edit);
        std::string out;
        EXPECT_EQ(inspect(path + " --check --no-histogram", &out), 1) << c.name << "\n" << out;
        EXPECT_NE(out.find(c.expect), std::string::npos) << c.name << "\n" << out;
        EXPECT_EQ(out.find("check: ok"), std::string::npos) << c.name;
    }
}

TEST(InspectCli, ALevelCountBeyondTheFilesGridsIsOneProblemAndQuick)
{
    // Found by fuzz_vdb: exshade_levels = 2^31 - 1 made --check list two billion missing levels
    // (69 s and 7 GB); readStack refused it already. Now both say the count exceeds the grids.
    const std::string p = dir() + "/levels-huge.vdb";
    {
        openvdb::io::File f(goodStack());
        f.open();
        auto meta = f.getMetadata();
        auto grids = f.getGrids();
        f.close();
        meta->insertMeta("exshade_levels", openvdb::Int32Metadata(2147483647));
        openvdb::io::File out(p);
        out.write(*grids, *meta);
    }
    std::string out;
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(inspect(p + " --check", &out), 1) << out;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
    EXPECT_NE(out.find("exshade_levels is 2147483647, more than the 8 a stack holds"), std::string::npos) << out;
    size_t missing = 0;
    for (size_t at = out.find("' is missing"); at != std::string::npos; at = out.find("' is missing", at + 1)) ++missing;
    EXPECT_LE(missing, 5u) << "at most one line per grid the file could hold, not one per claimed level";
    try {
        stack::readStack(p);
        ADD_FAILURE() << "readStack accepted exshade_levels = 2^31 - 1";
    } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find("exshade_levels"), std::string::npos) << e.what();
    }
}

TEST(InspectCli, ACorruptOrTruncatedFileFailsAndTheRestAreStillInspected)
{
    const std::string cut = dir() + "/cut.vdb", junk = dir() + "/junk.vdb";
    tst::run("head -c 3000 " + goodStack() + " > " + cut);
    std::ofstream(junk) << "not a vdb at all";
    std::string out;
    EXPECT_EQ(inspect(cut + " " + goodStack() + " " + junk + " --no-histogram", &out), 1) << out;
    EXPECT_NE(out.find("exshade-inspect: error: " + cut), std::string::npos) << out;
    EXPECT_NE(out.find("exshade-inspect: error: " + junk), std::string::npos) << out;
    EXPECT_NE(out.find(goodStack() + ": exshade stack"), std::string::npos) << "the good file between them was inspected";
    EXPECT_EQ(inspect(dir() + "/does-not-exist.vdb", &out), 1) << out;
}

TEST(InspectCli, JsonParsesAndMatchesTheTextOutput)
{
    std::string text, js;
    ASSERT_EQ(inspect(goodStack() + " --no-histogram", &text), 0);
    ASSERT_EQ(tst::run(tst::bin("exshade-inspect") + " " + goodStack() + " --json --check 2>/dev/null", &js), 0);
    const auto j = nlohmann::json::parse(js);
    ASSERT_EQ(j["files"].size(), 1u);
    const auto& f = j["files"][0];
    EXPECT_TRUE(f["ok"].get<bool>());
    EXPECT_TRUE(f["is_stack"].get<bool>());
    EXPECT_TRUE(f["problems"].empty());
    EXPECT_EQ(f["metadata"]["exshade_levels"], "3");
    ASSERT_EQ(f["grids"].size(), 4u); // density and 3 levels: the gradient is stored on request only
    for (const auto& g : f["grids"]) {
        const std::string line = "active " + std::to_string(g["active_voxels"].get<uint64_t>()) + " voxels, " +
                                 std::to_string(g["leaves"].get<uint64_t>()) + " leaves";
        EXPECT_NE(text.find(line), std::string::npos) << line;
        EXPECT_NE(text.find(g["name"].get<std::string>() + "  " + g["value_type"].get<std::string>()), std::string::npos);
    }
    // unit normals, stored in half precision: each component within 2^-11 relative
    EXPECT_TRUE(f["grids"][2]["lengths"]["max"].get<double>() <= 1.0 + 1e-3);
    EXPECT_TRUE(f["grids"][2]["half_on_disk"].get<bool>());
}

TEST(InspectCli, SlicesAreDrawn)
{
    const std::string png = dir() + "/slice.png";
    std::string out;
    ASSERT_EQ(inspect(goodStack() + " --slice normal_level_0:z:16 -o " + png, &out), 0) << out;
    auto in = OIIO::ImageInput::open(png);
    ASSERT_TRUE(in);
    EXPECT_GT(in->spec().width, 10);
    EXPECT_EQ(in->spec().nchannels, 3);
    in.reset();
    ASSERT_EQ(inspect(goodStack() + " --slice density:x:15 -o " + dir() + "/d.png", &out), 0) << out;
    EXPECT_EQ(inspect(goodStack() + " --slice density:x:9999 -o " + dir() + "/bad.png", &out), 1) << out;
    EXPECT_FALSE(tst::exists(dir() + "/bad.png"));
    EXPECT_EQ(inspect(goodStack() + " --slice density:w:3 -o " + dir() + "/bad.png", &out), 2) << out;
    EXPECT_EQ(inspect(goodStack() + " --slice nosuch:z:3 -o " + dir() + "/bad.png", &out), 1) << out;
}
