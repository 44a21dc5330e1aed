// exshade/stack/inspect.h — the facts exshade-inspect reports about any .vdb, and the stack check.
// Contract: describeFile reads every grid of the file (throws FileError naming the file if it is
// unreadable); statistics are over active values (tiles counted by their voxel count); for
// vector grids the length statistics and the zero/NaN/Inf counts; for exshade stacks the
// per-level filter and sigma and the mean angle between consecutive normal levels. A partitioned
// stack (stack/parts.h) is described as one: its parts' grids merged, the part count given.
// checkStack lists every problem it finds (empty: the stack is sound).
#pragma once
#include <openvdb/openvdb.h>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace exshade::stack {

struct Stats {
    double min = 0, max = 0, mean = 0, stddev = 0;
    std::map<int, double> percentiles;       ///< 1, 5, 25, 50, 75, 95, 99
    std::vector<uint64_t> histogram;         ///< 20 bins over [min, max]
};

struct GridFacts {
    std::string name, valueType, gridClass, vectorType;
    openvdb::Vec3d voxelSize{1.0};
    openvdb::math::Transform::ConstPtr transform;
    openvdb::CoordBBox indexBox;
    openvdb::Vec3d worldMin{0.0}, worldMax{0.0};
    uint64_t activeVoxels = 0, leaves = 0, tiles = 0;
    uint64_t memory = 0, denseBytes = 0;
    bool isScalar = false, isVector = false;
    Stats values;                            ///< scalars: the values; vectors: the lengths
    uint64_t zeroVectors = 0, nanCount = 0, infCount = 0;
    double minNonZeroLength = 0; ///< vectors: the shortest non-zero vector (0 when none)
    std::map<std::string, std::string> metadata; ///< all the grid's metadata (as vdb_print -m), as text
    std::optional<double> angleToPrevious;  ///< normal_level_i: mean angle to level i-1, degrees
    bool savedAsHalf = false;               ///< half precision on disk
    /// f when the grid is on the density's grid coarsened f times (1: the density's own), 0 when
    /// on neither or there is no density
    int coarsening = 0;
};

struct FileFacts {
    std::string path;
    bool isStack = false;
    size_t parts = 0; ///< a partitioned stack's part count (its grids are the parts' merged)
    std::map<std::string, std::string> metadata; ///< file metadata, as text
    std::vector<GridFacts> grids;
};

FileFacts describeFile(const std::string& path);

/// Problems of an exshade stack: missing levels, mismatched transforms, non-unit normals (beyond
/// `tolerance`; zero vectors are the documented "no direction" fallback and allowed), NaN/Inf,
/// a density that is not a fog volume, an unknown format version.
std::vector<std::string> checkStack(const FileFacts& facts, double tolerance = 1e-3);

} // namespace exshade::stack
