// exshade/stack/prepare.h — the whole of exshade-prep as one library call:
// import -> classify -> estimate gradient -> smooth into levels -> (write).
// Contract: options are validated first (UsageError); every stage's time is reported; the result
// holds the stack in memory; writing goes through writeStack (atomic).
#pragma once
#include "classify/classify.h"
#include "gradient/gradient.h"
#include "io/volume.h"
#include "stack/cascade.h"
#include "stack/coarsen.h"
#include "stack/smooth.h"
#include "stack/stack_file.h"
#include <functional>
#include <string>
#include <vector>

namespace exshade::stack {

struct PrepOptions {
    io::ImportOptions import;
    classify::Options classify;
    gradient::Estimator estimator = gradient::Estimator::BSPLINE; ///< see docs/METHOD.md, section 3
    SmoothOptions smooth;
    bool half = false;          ///< the density too half precision on disk (else only when that is lossless)
    /// Every level at the density's resolution and in float, as stacks of format 1 were (else
    /// levels 1.. on grids coarsened by their sigma, stack/coarsen.h, and the normals half).
    bool fullResolution = false;
    double coarseRatio = kCoarseRatio; ///< level i's voxel at most sigma_i / coarseRatio (coarsen.h)
    double coarseBound = kCoarseBound; ///< and its mean angle error at most this, degrees (coarsenWithin)
    bool keepGradient = false;  ///< store the gradient grid too (the renderer does not read it)
    int threads = 0;            ///< 0: all cores
    bool progress = false;      ///< draw progress bars on stderr
    void validate() const;
};

struct StageTime {
    std::string stage;
    double seconds;
    uint64_t peakBytes = 0; ///< the process's peak resident memory when the stage ended
};

struct PrepResult {
    Stack stack;
    classify::Result classification; ///< (density moved into stack)
    std::vector<StageTime> times;
};

/// What the normal cascade (stack/cascade.h) reads for a classified volume: its stored density
/// and normal set (not copied: `c` must outlive it), the estimator, the minimum gradient length
/// (1e-6 of the value range per smallest spacing) and the smoothing with its scale resolved.
CascadeInput cascadeInput(const classify::Result& c, const std::optional<openvdb::CoordBBox>& dataBox,
                          const PrepOptions& options);
/// Runs every stage on an imported volume. The source grid is released once it is classified
/// (the stack keeps its own copy of the stored voxels): pass it moved to free it then.
PrepResult prepare(io::Volume volume, const PrepOptions& options);
/// prepare() brick by brick (stack/cascade.h): the global choices first (classify::choose),
/// then for each brick of `brickSize` voxels (a multiple of 8) V, N and D from the source within
/// the brick grown by the cascade's reach and the dilations, and the cascade over the brick; the
/// parts merged. The same stack as prepare(), bit for bit (test_cascade); gaussian-direct, which
/// has no reach, is a UsageError. The decomposition a distributed prep runs; on one machine
/// it costs each brick's margin again.
PrepResult prepareInBricks(const io::Volume& volume, const PrepOptions& options, int brickSize);
/// What every part of a prep in bricks or parts shares: the global choices, the smoothing with
/// its scale resolved, how far around a part its sets must be right (the cascade's reach and the
/// dilations that make N and D), and the parts' owned boxes (disjoint, faces on multiples of 8).
struct PartPlan {
    classify::Choice choice;
    SmoothOptions smooth;
    openvdb::Coord margin;
    int radius = 0;
    std::vector<openvdb::CoordBBox> boxes;
};
/// The global choices over the whole source (classify::choose with the estimator's radius).
classify::Choice chooseFor(const io::Volume& volume, const PrepOptions& options);
/// The box that holds every voxel the stack stores (D): V's box grown by 1 + the estimator's radius.
openvdb::CoordBBox storedBounds(const classify::Choice& choice, const std::optional<openvdb::CoordBBox>& dataBox,
                                const PrepOptions& options);
/// The plan for given choices and boxes; `transform` and `dataBox` are the whole source's (a rank
/// of a distributed prep holds only its region of the source). UsageError for gaussian-direct.
PartPlan planFor(const classify::Choice& choice, const openvdb::math::Transform& transform,
                 const std::optional<openvdb::CoordBBox>& dataBox, const PrepOptions& options,
                 std::vector<openvdb::CoordBBox> boxes);
/// The choices, then cubes of `size` voxels (a multiple of 8) over storedBounds (brickBoxes).
PartPlan planCubes(const io::Volume& volume, const PrepOptions& options, int size);
/// The source region part `box` reads: the box grown by the halo and the margin. A source right
/// within it (the whole one, or a copy clipped to it) gives the part exactly.
openvdb::CoordBBox partRegion(const PartPlan& plan, const openvdb::CoordBBox& box);
/// The parts `which` of the plan handed to `onPart` one at a time, so only one is held: each a
/// stack (metadata included) of its owned box grown by a one-voxel halo, its levels at the
/// density's resolution (no coarsening: as --coarse-bound 0) and its normals half on disk;
/// parts with no stored voxel are skipped. `volume` must be right within each part's region.
/// The result holds the stack's metadata (for the manifest, stack/parts.h) and the choices, no
/// grids. Read together, all parts make prepare()'s stack at --coarse-bound 0 (test_parts).
PrepResult prepareParts(const io::Volume& volume, const PrepOptions& options, const PartPlan& plan,
                        const std::vector<size_t>& which,
                        const std::function<void(Stack&& part, const openvdb::CoordBBox& owned, size_t index)>& onPart);
/// prepareParts over every part of planCubes(volume, options, partSize).
PrepResult prepareInParts(const io::Volume& volume, const PrepOptions& options, int partSize,
                          const std::function<void(Stack&& part, const openvdb::CoordBBox& owned)>& onPart);
/// Imports `input` and runs every stage.
PrepResult prepareFile(const std::string& input, const PrepOptions& options);

} // namespace exshade::stack
