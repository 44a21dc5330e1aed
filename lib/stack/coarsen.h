// exshade/stack/coarsen.h — a smoothed normal level on a grid as coarse as its smoothing allows.
// Contract: level i, smoothed at world sigma_i, holds no detail finer than about sigma_i, so it is
// stored on a grid `factor` = 2^k times coarser than the density's (coarseFactor: the largest
// power of two whose voxel, along the density's widest spacing, is at most sigma_i / ratio). The
// coarse grid's voxel j is centred where the fine grid's index factor * j + (factor - 1) / 2 is
// (its transform: the density's, composed with that scale and offset), so the coarse voxels tile
// the fine ones in blocks of factor^3. It is active wherever a trilinear sample at a fine active
// voxel reads it (the 8 coarse voxels around the fine voxel's position), so no fine voxel of the
// normal set reads background, and each coarse value is the tent-weighted (the adjoint of
// trilinear interpolation, half-width `factor`) mean of the fine active voxels around it,
// renormalized to unit length (zero stays zero). levelFactor recognises such a transform.
#pragma once
#include <openvdb/openvdb.h>

namespace exshade::stack {

/// The coarsening ratio of the default stack: level i's voxel is at most sigma_i / kCoarseRatio
/// (docs/ACCURACY.md, "Compact stacks", measures the choice).
inline constexpr double kCoarseRatio = 1.0;

/// 2^k, the largest power of two (at least 1, at most 64) with 2^k * maxSpacing <= sigma / ratio.
int coarseFactor(double sigma, double maxSpacing, double ratio);

/// Where fine index `ijk` lies in the index space of the grid `factor` times coarser:
/// (ijk - (factor - 1) / 2) / factor (the one place that relation is written).
inline openvdb::Vec3d coarseIndexOf(const openvdb::Coord& ijk, int factor)
{
    return (ijk.asVec3d() - openvdb::Vec3d(0.5 * (factor - 1))) / double(factor);
}

/// The transform of a grid `factor` times coarser than `fine` (its voxels tiling the fine ones).
openvdb::math::Transform::Ptr coarseTransform(const openvdb::math::Transform& fine, int factor);

/// `level` (a normal level on the fine transform, its active values in leaves: prep's levels have
/// no active tiles) on the grid `factor` times coarser; `factor` 1 returns `level` itself.
openvdb::Vec3SGrid::Ptr coarsen(const openvdb::Vec3SGrid::Ptr& level, int factor);

/// How far `coarse` (`fine` coarsened `factor` times), read by trilinear interpolation at each of
/// fine's active voxels, turns its normal there: the mean and the 99th percentile of the angle,
/// degrees, over the voxels where both are non-zero (the percentile only when asked: it keeps
/// every angle, 4 bytes a fine voxel).
struct CoarseningError {
    double mean = 0.0, p99 = 0.0;
};
CoarseningError coarseningError(const openvdb::Vec3SGrid& fine, const openvdb::Vec3SGrid& coarse, int factor,
                                bool percentile = true);

/// The mean angle error (coarseningError) a coarsened level may make, degrees: the default
/// stack's bound (docs/ACCURACY.md, "Compact stacks": a smooth field stays far below it; the
/// levels of a real scan, whose normals turn within a voxel across folds and noise, far above).
inline constexpr double kCoarseBound = 1.5;

/// `level` coarsened by the largest factor, at most `maxFactor` (a power of two), whose mean angle
/// error is at most `boundDegrees`; `level` itself when no factor of 2 or more is (the search
/// stops at a factor whose error is over four times the bound).
openvdb::Vec3SGrid::Ptr coarsenWithin(const openvdb::Vec3SGrid::Ptr& level, int maxFactor, double boundDegrees);

/// The factor f when `level` is `fine` coarsened f times (1 when they are equal), else 0.
int levelFactor(const openvdb::math::Transform& level, const openvdb::math::Transform& fine);

} // namespace exshade::stack
