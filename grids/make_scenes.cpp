// exshade/grids/make_scenes.cpp — exshade-scenes: the tool is exshade::tools::scenes
// (scenes_tool.h), run under runTool for its exit status.
#include "common/tool.h"
#include "grids/scenes_tool.h"

int main(int argc, char** argv)
{
    return exshade::runTool("exshade-scenes", [&] { return exshade::tools::scenes::run(argc, argv); });
}
