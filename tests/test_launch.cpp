// The launchers bin/exshade-render and bin/exshade-prep (tools/launch/launch.cpp): each runs its
// tool from ../libexec/exshade/ with the same arguments, and hands it glibc's malloc tunables,
// appended to the caller's, unless EXSHADE_HUGE_PAGES=0 or the kernel is not in its "madvise"
// huge-page mode. Checked on a copy of the launcher whose "tool" is a script that prints what it
// was given. (On a machine whose kernel is not in "madvise" mode the launcher adds no tunables,
// and the test expects none: there the appending is not exercised.)
#include "support/testing.h"
#include <gtest/gtest.h>
#include <climits>
#include <cstdlib>
#include <fstream>
#include <string>
#include <sys/stat.h>

using namespace exshade;

namespace {

bool madviseMode()
{
    std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
    std::string line;
    return std::getline(f, line) && line.find("[madvise]") != std::string::npos;
}

/// A copy of bin/TOOL in DIR/bin, whose tool DIR/libexec/exshade/TOOL prints its arguments and
/// GLIBC_TUNABLES.
std::string fakeLayout(const std::string& name, const std::string& tool)
{
    const std::string dir = tst::tempDir(name);
    EXPECT_EQ(tst::run("mkdir -p " + dir + "/bin " + dir + "/libexec/exshade && cp " + tst::bin(tool) + " " + dir + "/bin/"), 0);
    const std::string script = dir + "/libexec/exshade/" + tool;
    std::ofstream(script) << "#!/bin/sh\nprintf 'args:'; for a in \"$@\"; do printf ' [%s]' \"$a\"; done\n"
                             "printf '\\ntunables:%s\\n' \"$GLIBC_TUNABLES\"\n";
    ::chmod(script.c_str(), 0755);
    return dir + "/bin/" + tool;
}

const std::string kOurs = "glibc.malloc.hugetlb=1:glibc.malloc.trim_threshold=4294967295"
                          ":glibc.malloc.mmap_threshold=33554432:glibc.malloc.top_pad=67108864";

} // namespace

TEST(Launch, TheToolGetsTheArgumentsAndTheTunables)
{
    for (const std::string tool : {"exshade-render", "exshade-prep"}) {
        const std::string launcher = fakeLayout("launch-" + tool, tool);
        std::string out;
        ASSERT_EQ(tst::run("env -u GLIBC_TUNABLES -u EXSHADE_HUGE_PAGES " + launcher + " 'a b' -o x.exr ''", &out), 0) << out;
        EXPECT_NE(out.find("args: [a b] [-o] [x.exr] []\n"), std::string::npos) << out;
        EXPECT_NE(out.find("tunables:" + std::string(madviseMode() ? kOurs : "") + "\n"), std::string::npos) << out;
        // the caller's tunables come first and stay
        ASSERT_EQ(tst::run("env -u EXSHADE_HUGE_PAGES GLIBC_TUNABLES=glibc.malloc.arena_max=2 " + launcher, &out), 0) << out;
        EXPECT_NE(out.find("tunables:glibc.malloc.arena_max=2" + std::string(madviseMode() ? ":" + kOurs : "") + "\n"),
                  std::string::npos) << out;
        // a caller's own hugetlb choice, and EXSHADE_HUGE_PAGES=0, leave them as they are
        ASSERT_EQ(tst::run("env -u EXSHADE_HUGE_PAGES GLIBC_TUNABLES=glibc.malloc.hugetlb=0 " + launcher, &out), 0) << out;
        EXPECT_NE(out.find("tunables:glibc.malloc.hugetlb=0\n"), std::string::npos) << out;
        ASSERT_EQ(tst::run("env -u GLIBC_TUNABLES EXSHADE_HUGE_PAGES=0 " + launcher, &out), 0) << out;
        EXPECT_NE(out.find("tunables:\n"), std::string::npos) << out;
    }
}

TEST(Launch, AMissingToolIsOneErrorLineNamingIt)
{
    const std::string dir = tst::tempDir("launch-missing");
    ASSERT_EQ(tst::run("mkdir -p " + dir + "/bin && cp " + tst::bin("exshade-render") + " " + dir + "/bin/"), 0);
    char real[PATH_MAX];
    ASSERT_NE(::realpath(dir.c_str(), real), nullptr); // as /proc/self/exe names it (TMPDIR may hold links)
    std::string out;
    EXPECT_EQ(tst::run(dir + "/bin/exshade-render --help", &out), 127);
    EXPECT_EQ(out, "exshade-render: error: cannot run " + std::string(real) +
                       "/bin/../libexec/exshade/exshade-render: No such file or directory\n");
}

TEST(Launch, TheRealToolsRunThroughTheirLaunchers)
{
    for (const std::string tool : {"exshade-render", "exshade-prep"}) {
        std::string out;
        EXPECT_EQ(tst::run(tst::bin(tool) + " --help", &out), 0) << out;
        EXPECT_NE(out.find("usage: " + tool + " "), std::string::npos) << out.substr(0, 200);
    }
}
