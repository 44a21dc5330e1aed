// exshade/tools/exshade-inspect/main.cpp — exshade-inspect: the tool is exshade::tools::inspect
// (inspect_tool.h), run under runTool for its exit status.
#include "common/tool.h"
#include "tools/exshade-inspect/inspect_tool.h"

int main(int argc, char** argv)
{
    return exshade::runTool("exshade-inspect", [&] { return exshade::tools::inspect::run(argc, argv); });
}
