// exshade/tools/exshade-view/main.cpp — exshade-view: the tool is exshade::tools::view
// (view_tool.h), run under runTool for its exit status.
#include "common/tool.h"
#include "tools/exshade-view/view_tool.h"

int main(int argc, char** argv)
{
    return exshade::runTool("exshade-view", [&] { return exshade::tools::view::run(argc, argv); });
}
