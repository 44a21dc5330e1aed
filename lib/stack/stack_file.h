// exshade/stack/stack_file.h — the stack file: one .vdb with the density, the normal levels (each
// on the density's grid or a power-of-two coarsening of it, stack/coarsen.h), the gradient when
// asked for, and exshade_* metadata (see docs/STACK_FORMAT.md).
// Contract: writeStack writes to a temporary file beside `path` and renames it, so a failure leaves
// no partial file; grids are Blosc-compressed (zip where Blosc is absent); the normals are half
// precision on disk when `halfNormals` or `half`, the density (and gradient) when `half`.
// readStack reads format versions 1 (every grid on the density's transform, a gradient always)
// and 2, checks that every level named by the metadata is present and of the right type, and
// throws FileError naming the file and the missing or wrong grid; the gradient is read when asked
// for and present.
#pragma once
#include "stack/smooth.h"
#include <openvdb/openvdb.h>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace exshade::stack {

inline constexpr int kFormatVersion = 2;

/// What the stack's metadata says about how it was made.
struct StackInfo {
    int formatVersion = kFormatVersion;
    std::string estimator, filter, source, toolVersion, commandLine, valueTransform = "none";
    std::string thresholdRule;
    double thresholdLo = 0, thresholdHi = 0;
    double valueMin = 0, valueMax = 0, otsu = 0, p01 = 0, p50 = 0, p99 = 0;
    // the smoothing parameters default to SmoothOptions' (one default per parameter); readStack
    // falls back to these when a file lacks the key
    double scale = SmoothOptions{}.scale; ///< world sigma of level 1 (the smoothing scale; 0: not recorded)
    double rangeSigma = SmoothOptions{}.rangeSigma, densitySigma = SmoothOptions{}.densitySigma;
    /// the cascade's dense taps (SmoothOptions::denseTaps); a file without the key predates them: sparse
    bool denseTaps = SmoothOptions{}.denseTaps;
    std::vector<double> levelSigmas;   ///< effective spatial sigma of each level, world units
    std::array<double, 3> up{0.0, 1.0, 0.0};   ///< world "up" for the default camera
    std::string frame = "none";        ///< the world frame: "RAS" (anatomical) or "none" (docs/FRAMES.md)
    std::string frameSource;           ///< where the transform came from (sform, qform, ...)
    bool half = false;        ///< the density (and gradient) half precision on disk
    bool halfNormals = false; ///< the normal levels half precision on disk
};

struct Stack {
    openvdb::FloatGrid::Ptr density;
    openvdb::Vec3SGrid::Ptr gradient; ///< null unless prep kept it (--gradient) and it was read
    std::vector<openvdb::Vec3SGrid::Ptr> levels;
    StackInfo info;
};

/// What to read of a stack: the renderer needs the density and the levels, not the gradient.
struct StackReadOptions {
    bool gradient = true;
};

/// The file metadata of a stack of `levels` levels described by `info` (exshade_* keys).
openvdb::MetaMap stackMetadata(const StackInfo& info, int levels);
/// The stack metadata of file `path`, each number finite, the up vector non-zero and the frame one
/// exshade knows; a file of another format version is a FileError.
StackInfo readStackInfo(const std::string& path, const openvdb::MetaMap& meta);
/// exshade_levels of file `path`: at least 1, at most kMaxLevels (FileError otherwise).
int stackLevelCount(const std::string& path, const openvdb::MetaMap& meta);
/// Writes the stack, its metadata (stackMetadata) with `extra` file metadata added.
void writeStack(const std::string& path, const Stack& stack, const openvdb::MetaMap& extra = {});
/// Checks the file once (io::checkVdbFile), then reads the grids in parallel, one io::File each.
Stack readStack(const std::string& path, const StackReadOptions& options = {});
/// The stack in `path` when it is a .vdb whose metadata marks it as one; nullopt for any other
/// file name or a .vdb without exshade_format_version. A corrupt .vdb throws as readStack does.
std::optional<Stack> readStackIfStack(const std::string& path, const StackReadOptions& options = {});
/// True when the file's metadata marks it as an exshade stack.
bool isStackFile(const std::string& path);


} // namespace exshade::stack
