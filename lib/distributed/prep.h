// exshade/distributed/prep.h — exshade-prep over MPI ranks: a partitioned stack (stack/parts.h)
// whose parts the ranks prepare side by side (docs/STACK_FORMAT.md, "Partitioned stacks").
// Contract (a collective: every rank of `world` calls it with the same arguments): rank 0 imports
// the input (formats are read by one reader; a .nii.gz cannot be read in parallel), makes the
// global choices (classify) and a k-d partition into `parts` parts balanced by visible voxels
// (stack/partition.h; 0: one a rank), and sends each rank the plan and only the region of the
// source its parts read (their boxes grown by the cascade's reach and the halo); part i is
// prepared by rank i mod size, into the shared parts folder (the ranks share a file system);
// rank 0 gathers the parts and writes the manifest last. Every voxel of every grid, read through
// the manifest, is bit-identical to a one-process prep's at --coarse-bound 0. A failure on any
// rank stops every rank at the next step with the same error ("rank R: ..."), leaves no manifest
// and no parts folder, and is thrown on every rank.
#pragma once
#include "distributed/world.h"
#include "stack/prepare.h"
#include <string>
#include <vector>

namespace exshade::distributed {

struct PrepRun {
    stack::PrepResult result;         ///< the metadata and the choices (rank 0), no grids
    size_t parts = 0;                 ///< parts written (all ranks')
    uint64_t bytes = 0;               ///< of the part files
    uint64_t densityVoxels = 0, normalVoxels = 0; ///< stored in all parts, halos included
    uint64_t sourceBytes = 0;         ///< the largest region of the source a rank was sent, serialized
    std::vector<stack::StageTime> times; ///< rank 0's stages; peak memory: the largest over the ranks
};

PrepRun prepare(const World& world, const std::string& input, const std::string& output, const stack::PrepOptions& options,
                int parts, const std::string& toolVersion, const std::string& commandLine);

} // namespace exshade::distributed
