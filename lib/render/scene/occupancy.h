// exshade/render/scene/occupancy.h — where a transfer function can make a density visible, per cell.
// Contract: the occupancy of a density grid for a transfer table is an OpenVDB mask grid, in the
// density's transform, whose active voxels are the cells that can be visible: the cell at voxel
// c holds the 8 voxels c + {0,1}^3 that a trilinear sample with floor(p) = c blends, and it is
// active when the table can be visible anywhere in the range of those 8 values
// (TransferTable::anyVisible, so a skipped span and a marched one shade identically). An 8^3
// block with no active cell has no leaf, and the tree holds no active tiles: its missing nodes of
// every level (8^3, 128^3, 4096^3) are the empty space a ray crosses in one jump. When the
// background itself can be visible, every cell of the density's active box (grown by one) is
// active. Built in parallel over leaves; the result does not depend on the thread count.
// `sink`, if given, is handed each leaf the tree keeps with the 9^3 density voxels its cells blend
// (render/march/block.h), which the build reads anyway: render/scene/density_bricks.h keeps them. It is called
// from several threads at once, in no fixed order, and not at all when the background is visible.
// With a `region`, the occupancy is the part's: the cells outside region->cells stay inactive (a
// leaf none of whose cells is inside is never built), so a part's frame composites its own cells.
#pragma once
#include "render/scene/transfer_function.h"
#include <openvdb/openvdb.h>
#include <functional>

namespace exshade::render {

/// The cells of a part of a whole (render/scene/scene.h, WholeOf): only cells in `cells` are
/// active, and where the background shows, the cells of the whole density's box `densityBox`.
struct OccupancyRegion {
    openvdb::CoordBBox cells, densityBox;
};

using BlockSink = std::function<void(const openvdb::Coord& origin, const float (&block)[9][9][9])>;

openvdb::MaskGrid::Ptr buildOccupancy(const openvdb::FloatGrid& density, const TransferTable& table,
                                      const BlockSink& sink = {}, const OccupancyRegion* region = nullptr);

} // namespace exshade::render
