// exshade tests: the distributed prep under mpirun (distributed/prep.h), on this one machine
// (--oversubscribe, as root in CI --allow-run-as-root). At 1, 2, 3 and 4 ranks, on an analytic
// scene whose k-d parts cut through its surface and on Colin27, the partitioned stack reads as
// the one-process stack at --coarse-bound 0 bit for bit (density and every level); more parts
// than ranks too. A rank that fails (rank 1 alone is given a memory limit its parts exceed)
// stops every rank: exit status 1, one error line naming the rank and the problem, no manifest
// and no parts folder; a missing input fails on rank 0 alike. Without mpirun --parts runs the
// same path in one process.
#include "stack/parts.h"
#include "stack/stack_file.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <filesystem>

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
    for (const int ranks : {1, 2, 3, 4}) {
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
