// exshade-inspect's option table (tools/exshade-inspect/inspect_tool.h, the library exshade_inspect_tool):
// help and parser agree, and the parser's edge cases.
#include "tools/exshade-inspect/inspect_tool.h"
#include "support/options.h"
#include "support/testing.h"
#include <gtest/gtest.h>

using namespace exshade;
using namespace exshade::tools::inspect;

namespace {

Cli parseArgs(std::vector<std::string> args)
{
    exshade::tst::Argv a("exshade-inspect", std::move(args));
    return parse(a.argc(), a.argv());
}

} // namespace

TEST(InspectOptions, HelpListsEveryOptionTheParserTakesAndNothingElse)
{
    Cli c;
    const auto cl = commandLine(c);
    exshade::tst::expectHelpMatchesTable(cl.names(), cl.help());
}

TEST(InspectOptions, TheToolAcceptsEveryOptionItsHelpNames)
{
    exshade::tst::expectToolAcceptsEveryOptionItsHelpNames("exshade-inspect", exshade::tst::bin("exshade-inspect"));
}

TEST(InspectOptions, FilesInOrderAndOptionsAnywhere)
{
    const auto c = parseArgs({"a.vdb", "--check", "b.vdb", "--tolerance=0.01", "c.vdb", "--no-histogram"});
    EXPECT_EQ(c.files, (std::vector<std::string>{"a.vdb", "b.vdb", "c.vdb"}));
    EXPECT_TRUE(c.check);
    EXPECT_EQ(c.tolerance, 0.01);
    EXPECT_FALSE(c.histogram);
    EXPECT_EQ(parseArgs({"a.vdb", "--slice", "density:z:-1", "--output", "s.png"}).slice, "density:z:-1");
    EXPECT_THROW(parseArgs({"a.vdb", "--tolerance", "2"}), exshade::UsageError);
    EXPECT_THROW(parseArgs({"a.vdb", "-o", "s.png"}), exshade::UsageError); // -o is for --slice
}
