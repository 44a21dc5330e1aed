// exshade-prep's option table (tools/exshade-prep/prep_tool.h, the library exshade_prep_tool):
// help and parser agree, and the parser's edge cases.
#include "tools/exshade-prep/prep_tool.h"
#include "support/options.h"
#include "support/testing.h"
#include <gtest/gtest.h>

using namespace exshade;
using namespace exshade::tools::prep;

namespace {

Cli parseArgs(std::vector<std::string> args)
{
    exshade::tst::Argv a("exshade-prep", std::move(args));
    return parse(a.argc(), a.argv());
}

std::string usageError(std::vector<std::string> args)
{
    try {
        parseArgs(std::move(args));
    } catch (const exshade::UsageError& e) {
        return e.what();
    }
    return "(no error)";
}

} // namespace

TEST(PrepOptions, HelpListsEveryOptionTheParserTakesAndNothingElse)
{
    Cli c;
    const auto cl = commandLine(c);
    exshade::tst::expectHelpMatchesTable(cl.names(), cl.help());
}

TEST(PrepOptions, TheToolAcceptsEveryOptionItsHelpNames)
{
    exshade::tst::expectToolAcceptsEveryOptionItsHelpNames("exshade-prep", exshade::tst::bin("exshade-prep"));
}

TEST(PrepOptions, DefaultsShownAreTheLibrarysDefaults)
{
    Cli c;
    const std::string help = commandLine(c).help();
    const stack::PrepOptions d;
    EXPECT_NE(help.find(gradient::estimatorNames() + " (default: " + gradient::estimatorName(d.estimator) + ")"),
              std::string::npos) << help;
    EXPECT_NE(help.find(stack::filterNames() + " (default: " + stack::filterName(d.smooth.filter) + ")"), std::string::npos)
        << help;
    EXPECT_NE(help.find(io::rawTypeNames() + " (default: " + io::rawTypeName(io::ImportOptions::kRawType) + ")"),
              std::string::npos) << help;
    EXPECT_NE(help.find("(default: " + std::to_string(d.smooth.levels) + ")"), std::string::npos) << help;
    EXPECT_NE(help.find("(default: " + cli::formatNumber(d.smooth.rangeSigma) + ")"), std::string::npos) << help;
}

TEST(PrepOptions, ValuesAreParsedStrictlyAndNameTheOption)
{
    EXPECT_EQ(usageError({"a.nii", "-o", "b.vdb", "--levels", "0"}), "--levels: 0 is out of range [1, 8]");
    EXPECT_EQ(usageError({"a.nii", "-o", "b.vdb", "--levels=9"}), "--levels: 9 is out of range [1, 8]");
    EXPECT_EQ(usageError({"a.nii", "-o", "b.vdb", "--scale", "1x"}), "--scale: '1x' is not a number");
    EXPECT_EQ(usageError({"a.nii", "-o", "b.vdb", "--dims", "1,2"}), "--dims: '1,2' needs 3 comma-separated integers");
    EXPECT_EQ(usageError({"a.nii", "-o", "b.vdb", "--up", "0,0,0"}), "--up must be a non-zero vector");
    EXPECT_NE(usageError({"a.nii", "-o", "b.vdb", "--estimator", "sobel"}).find("bspline"), std::string::npos);
    EXPECT_EQ(usageError({"a.nii", "-o"}), "-o needs a value");
    EXPECT_EQ(usageError({"a.nii", "--output"}), "--output needs a value");
    EXPECT_EQ(usageError({"a.nii", "-o", "b.vdb", "--bogus"}), "unknown option '--bogus' (see --help)");
    EXPECT_EQ(usageError({"a.nii", "-o", "b.vdb", "--bogus=1"}), "unknown option '--bogus' (see --help)");
    EXPECT_EQ(usageError({"a.nii", "b.nii", "-o", "b.vdb"}), "more than one input given ('a.nii' and 'b.nii')");
    EXPECT_EQ(usageError({"a.nii"}), "no output given: -o STACK.vdb");
    EXPECT_EQ(usageError({"a.nii", "-o", "b.vdb", "--window", "0,1", "--percentile", "1,99"}),
              "--window and --percentile exclude each other");
}

TEST(PrepOptions, EqualsFormNegativeValuesAndRepeats)
{
    auto c = parseArgs({"a.nii", "--output=b.vdb", "--threshold", "-30", "--window=-100,200", "--levels", "2", "--levels", "3"});
    EXPECT_EQ(c.output, "b.vdb");
    EXPECT_EQ(*c.prep.classify.threshold, -30.0);
    EXPECT_EQ((*c.prep.import.window)[0], -100.0);
    EXPECT_EQ(c.prep.smooth.levels, 3); // the last occurrence wins
    // every occurrence is checked, not only the last
    EXPECT_EQ(usageError({"a.nii", "-o", "b.vdb", "--levels", "99", "--levels", "3"}), "--levels: 99 is out of range [1, 8]");
    // a value is taken as given, even one that looks like an option
    EXPECT_EQ(parseArgs({"a.nii", "-o", "--quiet"}).output, "--quiet");
    EXPECT_FALSE(parseArgs({"a.nii", "-o", "--quiet"}).quiet);
}

TEST(PrepOptions, HelpChecksTheValuesGivenButNeedsNoInput)
{
    EXPECT_FALSE(parseArgs({"--help"}).help.empty());
    EXPECT_FALSE(parseArgs({"-h", "--levels", "3"}).help.empty());
    EXPECT_EQ(usageError({"--help", "--levels", "0"}), "--levels: 0 is out of range [1, 8]");
    EXPECT_EQ(usageError({"--help", "--bogus"}), "unknown option '--bogus' (see --help)");
}
