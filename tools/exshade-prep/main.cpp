// exshade/tools/exshade-prep/main.cpp — exshade-prep: the tool is exshade::tools::prep
// (prep_tool.h), run under runTool for its exit status, in the MPI world when mpirun started it.
#include "common/tool.h"
#include "tools/exshade-prep/prep_tool.h"

int main(int argc, char** argv)
{
    const exshade::distributed::World world(&argc, &argv); // MPI only under mpirun
    // under mpirun every rank fails alike (distributed::World::agree): rank 0 reports
    return exshade::runTool("exshade-prep", [&] { return exshade::tools::prep::run(argc, argv, world); }, world.rank() == 0);
}
