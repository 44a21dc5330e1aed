// exshade/io/vdb_file.h — reading .vdb files safely: a structural check before OpenVDB parses.
// Contract: checkVdbFile walks the whole file the way OpenVDB 10's reader will — header, file
// metadata, every grid descriptor, and for every grid its metadata, transform, tree topology (root
// table, internal and leaf node masks) and every compressed value buffer (zip and Blosc size
// fields, Blosc chunk headers, mask-compression flags) — without decompressing anything. Every
// count, length, offset and size must agree with the tree's shape, the node's voxel count and the
// bytes left in the grid, so that a file of N bytes can never make OpenVDB allocate more than its
// validated structure needs, read past a buffer, or desynchronize. A truncated or corrupt file
// throws FileError naming the file and what is wrong. What OpenVDB would read but exshade cannot
// validate (grid types other than the scalar/vector trees listed in docs/STACK_FORMAT.md,
// frustum transforms, files without grid offsets, pre-2.0 file versions) is refused the same way.
// Resource bound: the estimated in-memory size of all the file's trees (of the grids read, for
// readVdbGrids) must fit the memory limit (physical memory, or EXSHADE_MEMORY_LIMIT_MB when set),
// else FileError with the estimate. Grids are checked in parallel, one reader each; the error
// reported is the first failing grid's in file order, whatever the thread count.
// Reads only; thread-safe.
#pragma once
#include <openvdb/openvdb.h>
#include <cstdint>
#include <string>
#include <vector>

namespace exshade::io {

/// What the structural check learnt about one grid (instances report their parent's tree).
struct VdbGridSummary {
    std::string name;          ///< the descriptor's grid name (without a uniqueness suffix)
    std::string type;          ///< tree type name, e.g. Tree_float_5_4_3
    bool half = false;         ///< stored as half floats
    uint64_t leafCount = 0;
    double activeVoxels = 0;   ///< active voxels in leaves plus the volume of active tiles
    uint64_t memoryBytes = 0;  ///< estimate of the tree's size once loaded, plus read scratch
};
struct VdbSummary {
    uint32_t fileVersion = 0;
    std::vector<VdbGridSummary> grids;
    uint64_t memoryBytes = 0;  ///< sum over grids
};

/// The memory limit checkVdbFile applies: EXSHADE_MEMORY_LIMIT_MB if set (a positive integer),
/// else the machine's physical memory.
uint64_t memoryLimitBytes();

VdbSummary checkVdbFile(const std::string& path);

/// Every grid and the file metadata of a .vdb, after checkVdbFile. Throws FileError naming the
/// file ("cannot read as OpenVDB: ...") for anything OpenVDB itself refuses.
struct VdbContents {
    openvdb::MetaMap::Ptr metadata;
    openvdb::GridPtrVecPtr grids;
    VdbSummary summary;
};
VdbContents readVdbFile(const std::string& path);
/// The file metadata of a .vdb, without its grids: checks what io::File::open reads (the header,
/// the file metadata, the grid descriptors); the summary lists the grids' names and types only.
VdbContents readVdbMetadata(const std::string& path);
/// The grids named `names` of a .vdb (in `names` order): the header, then only these grids (and
/// the parents of instances among them) are checked as checkVdbFile checks them, in parallel,
/// their memory estimate against the limit, then they are read in parallel, one io::File each.
/// A name the file lacks throws FileError naming it. A grid not named is neither checked nor read.
openvdb::GridPtrVec readVdbGrids(const std::string& path, const std::vector<std::string>& names);

} // namespace exshade::io
