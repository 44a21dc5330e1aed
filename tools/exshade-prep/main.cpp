// exshade/tools/exshade-prep/main.cpp — exshade-prep: the tool is exshade::tools::prep
// (prep_tool.h), run under runTool for its exit status.
#include "common/tool.h"
#include "tools/exshade-prep/prep_tool.h"

int main(int argc, char** argv)
{
    return exshade::runTool("exshade-prep", [&] { return exshade::tools::prep::run(argc, argv); });
}
