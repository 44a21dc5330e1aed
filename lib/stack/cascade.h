// exshade/stack/cascade.h — the normal cascade (gradient, level 0, the smoothed levels), over the
// whole normal set or over one brick of it.
// Contract: every stage is a local stencil, so level L-1 at a voxel depends on the density and
// the normal set N only within cascadeReach voxels of it along each index axis: the gradient
// estimator's radius, plus each smoothing step's reach (stepReach). cascade() over a brick
// `owned` computes every grid on N's voxels within owned expanded by what the later stages read,
// and returns them clipped to owned; given a density and normal set that are right within
// owned expanded by cascadeReach (the whole grids, or a part of them that covers this), its
// values are bit-identical to the whole cascade's on owned: the same arithmetic on the same
// inputs. Bricks whose boxes partition the index space (brickBoxes), merged (mergeBrick), give
// the whole cascade exactly; a brick that holds all of N runs as the whole cascade. gaussian-direct, whose taps reach to the edge of the active box, has
// no reach and runs only whole. This is the unit a bounded-memory or distributed prep runs per
// part; on one machine the whole cascade is cheaper (a brick recomputes its margin).
#pragma once
#include "gradient/gradient.h"
#include "stack/smooth.h"
#include <openvdb/openvdb.h>
#include <functional>
#include <optional>
#include <vector>

namespace exshade::stack {

/// What the cascade reads: the stored density, the normal set N, the data box of a dense import
/// (estimator taps clamp to it), the estimator, the gradient length below which level 0 is the
/// zero vector, and the smoothing (its scale resolved, > 0).
struct CascadeInput {
    const openvdb::FloatGrid* density = nullptr;
    const openvdb::MaskGrid* normals = nullptr;
    std::optional<openvdb::CoordBBox> dataBox;
    gradient::Estimator estimator = gradient::Estimator::BSPLINE;
    float minLength = 0.0f;
    SmoothOptions smooth;
    bool keepGradient = false; ///< return the gradient too (else it is freed once normalized)
};

/// Called as the cascade goes: after the gradient, and after each smoothed level (for stage
/// times and a progress bar).
struct CascadeHooks {
    std::function<void()> onGradient, onLevel;
};

/// The gradient (on N, when kept) and the normal levels 0 .. L-1, named as in a stack.
struct Cascade {
    openvdb::Vec3SGrid::Ptr gradient;
    std::vector<openvdb::Vec3SGrid::Ptr> levels;
};

/// The reach of the whole cascade, in voxels along each index axis of a grid of voxel size
/// `spacing`; none for gaussian-direct.
std::optional<openvdb::Coord> cascadeReach(const CascadeInput& in, const openvdb::Vec3d& spacing);

/// The cascade over all of N (owned empty), or over the brick `owned` (Error for gaussian-direct).
Cascade cascade(const CascadeInput& in, const std::optional<openvdb::CoordBBox>& owned = std::nullopt,
                const CascadeHooks& hooks = {});

/// Boxes of `size` voxels a side (a multiple of 8, so no leaf straddles two), aligned to
/// multiples of `size`, that cover `bounds`: a partition of the index space restricted to it.
std::vector<openvdb::CoordBBox> brickBoxes(const openvdb::CoordBBox& bounds, int size);

/// `part`'s voxels moved into `whole` (which becomes `part` when empty); they must be disjoint.
template<typename GridPtr>
void mergeDisjoint(GridPtr& whole, GridPtr& part)
{
    if (!part) return;
    if (!whole) whole = std::move(part);
    else whole->tree().merge(part->tree()); // every leaf of part moves over
}

/// `brick`'s grids moved into `whole`'s (mergeDisjoint); bricks are disjoint.
void mergeBrick(Cascade& whole, Cascade&& brick);

} // namespace exshade::stack
