// exshade/tools/exshade-render/main.cpp — exshade-render: the tool is exshade::tools::render
// (render_tool.h), run under runTool for its exit status.
#include "common/tool.h"
#include "tools/exshade-render/render_tool.h"

int main(int argc, char** argv)
{
    return exshade::runTool("exshade-render", [&] { return exshade::tools::render::run(argc, argv); });
}
