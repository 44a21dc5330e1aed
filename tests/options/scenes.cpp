// exshade-scenes's option table (grids/scenes_tool.h, the library exshade_scenes_tool):
// help and parser agree.
#include "grids/scenes_tool.h"
#include "support/options.h"
#include "support/testing.h"
#include <gtest/gtest.h>

using namespace exshade;
using namespace exshade::tools::scenes;

TEST(ScenesOptions, HelpListsEveryOptionTheParserTakesAndNothingElse)
{
    Cli c;
    const auto cl = commandLine(c);
    exshade::tst::expectHelpMatchesTable(cl.names(), cl.help());
}

TEST(ScenesOptions, TheToolAcceptsEveryOptionItsHelpNames)
{
    exshade::tst::expectToolAcceptsEveryOptionItsHelpNames("exshade-scenes", EXSHADE_SCENES);
}
