// exshade-render's option table (tools/exshade-render/render_tool.h, the library exshade_render_tool):
// help and parser agree, and the parser's edge cases.
#include "tools/exshade-render/render_tool.h"
#include "support/options.h"
#include "support/testing.h"
#include <gtest/gtest.h>

using namespace exshade;
using namespace exshade::tools::render;

namespace {

Cli parseArgs(std::vector<std::string> args)
{
    exshade::tst::Argv a("exshade-render", std::move(args));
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

TEST(RenderOptions, HelpListsEveryOptionTheParserTakesAndNothingElse)
{
    Cli c;
    const auto cl = commandLine(c);
    exshade::tst::expectHelpMatchesTable(cl.names(), cl.help());
}

TEST(RenderOptions, TheToolAcceptsEveryOptionItsHelpNames)
{
    exshade::tst::expectToolAcceptsEveryOptionItsHelpNames("exshade-render", exshade::tst::bin("exshade-render"));
}

TEST(RenderOptions, HelpListsTheLibrarysNamesAndDefaults)
{
    Cli c;
    const std::string help = commandLine(c).help();
    const render::RenderOptions r;
    const render::CameraOptions cam;
    EXPECT_NE(help.find(shading::modelNames() + " (default: " + shading::modelName(r.model) + ")"), std::string::npos) << help;
    EXPECT_NE(help.find(render::viewNames() + ": "), std::string::npos) << help;
    EXPECT_NE(help.find(shading::weightSchemeNames() + ": "), std::string::npos) << help;
    for (const auto& p : render::TransferFunction::presetNames()) EXPECT_NE(help.find(p), std::string::npos) << p;
    EXPECT_NE(help.find("(default: " + cli::formatNumber(r.step) + ")"), std::string::npos) << help;
    EXPECT_NE(help.find("(default: " + std::to_string(cam.width) + "," + std::to_string(cam.height) + ")"), std::string::npos);
    EXPECT_NE(help.find("(default: " + cli::formatNumber(r.shade.exaggeration) + ")"), std::string::npos);
}

TEST(RenderOptions, NegativeNumbersAreValues)
{
    const auto c = parseArgs({"s.vdb", "-o", "x.exr", "--azimuth", "-30", "--light", "-1,1,1", "--elevation=-20",
                              "--eye", "-5,0,0", "--up", "0,0,-1"});
    EXPECT_EQ(c.camera.azimuth, -30.0);
    EXPECT_EQ(c.render.light, glm::dvec3(-1, 1, 1));
    EXPECT_EQ(c.camera.elevation, -20.0);
    EXPECT_TRUE(c.elevationGiven);
    EXPECT_EQ(*c.camera.eye, glm::dvec3(-5, 0, 0));
    EXPECT_EQ(*c.camera.up, glm::dvec3(0, 0, -1));
    EXPECT_EQ(usageError({"s.vdb", "-o", "x.exr", "--azimuth", "-4000"}), "--azimuth: -4000 is out of range [-3600, 3600]");
}

TEST(RenderOptions, RepeatsTheLastWinsAndEachIsChecked)
{
    const auto c = parseArgs({"s.vdb", "-o", "x.exr", "--step", "1", "--step", "2", "--shading", "lit", "--shading", "toon"});
    EXPECT_EQ(c.render.step, 2.0);
    EXPECT_EQ(c.render.model, shading::Model::Toon);
    EXPECT_EQ(usageError({"s.vdb", "-o", "x.exr", "--step", "99", "--step", "1"}), "--step: 99 is out of range [0.01, 16]");
}

TEST(RenderOptions, ArgumentsThatAreNotOptions)
{
    EXPECT_EQ(usageError({"s.vdb", "-o", "x.exr", "-5"}), "unknown option '-5' (see --help)");
    EXPECT_EQ(usageError({"s.vdb", "-o", "x.exr", "-"}), "unknown option '-' (see --help)");
    EXPECT_EQ(usageError({"s.vdb", "-o", "x.exr", "--quiet=no"}), "--quiet takes no value");
    EXPECT_EQ(usageError({"-o", "x.exr"}), "no input given (see --help)");
    // "--" ends the options: what follows is an input, even if it starts with '-'
    EXPECT_EQ(parseArgs({"-o", "x.exr", "--", "-odd.vdb"}).input, "-odd.vdb");
    EXPECT_EQ(usageError({"s.vdb", "-o", "x.png"}).find("-o x.png: the output is an OpenEXR file"), 0u);
    EXPECT_EQ(usageError({"s.vdb", "-o", "x.exr", "--focus-radius", "3"}), "--focus-radius needs --focus");
}
