// exshade/tools/exshade-render/main.cpp — exshade-render: the tool is exshade::tools::render
// (render_tool.h), run under runTool for its exit status, in the MPI world when mpirun started it.
#include "common/tool.h"
#include "tools/exshade-render/render_tool.h"

int main(int argc, char** argv)
{
    const exshade::distributed::World world(&argc, &argv); // MPI only under mpirun
    // under mpirun every rank fails alike (distributed::step): rank 0 reports
    return exshade::runTool("exshade-render", [&] { return exshade::tools::render::run(argc, argv, world); },
                            world.rank() == 0);
}
