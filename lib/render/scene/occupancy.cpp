#include "render/scene/occupancy.h"
#include "render/march/block.h"
#include "common/error.h"
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <algorithm>
#include <cmath>

namespace exshade::render {

using namespace openvdb;

MaskGrid::Ptr buildOccupancy(const FloatGrid& d, const TransferTable& table, const BlockSink& sink, const OccupancyRegion* region)
{
    auto occ = MaskGrid::create(false);
    occ->setTransform(d.transform().copy());
    const CoordBBox cb = d.evalActiveVoxelBoundingBox();
    if (cb.empty() && !region) return occ; // (a part without voxels may still show the background)
    auto& ot = occ->tree();
    const float bg = d.background();
    if (table.anyVisible(bg, bg)) {
        CoordBBox fill = (region ? region->densityBox : cb).expandBy(1); // the background itself shows: no skipping
        if (region) fill.intersect(region->cells);
        if (!fill.empty()) ot.sparseFill(fill, true, true);
        ot.voxelizeActiveTiles();
        return occ;
    }
    // Leaves: the density's leaves and their negative neighbours (whose last cells reach into them).
    for (auto it = d.tree().cbeginLeaf(); it; ++it)
        for (int c = 0; c < 8; ++c) {
            const Coord o = it->origin().offsetBy((c & 1) ? -8 : 0, (c & 2) ? -8 : 0, (c & 4) ? -8 : 0);
            if (!region || region->cells.hasOverlap(CoordBBox::createCube(o, 8))) ot.touchLeaf(o);
        }
    for (auto it = d.tree().cbeginValueOn(); it; ++it) // active tiles (rare after prep)
        if (it.isTileValue() && table.anyVisible(*it, *it)) {
            CoordBBox b;
            it.getBoundingBox(b);
            b.expand(1);
            if (region) b.intersect(region->cells);
            if (!b.empty()) ot.sparseFill(b, true, true);
        }
    ot.voxelizeActiveTiles();
    tree::LeafManager<MaskTree> leaves(ot);
    leaves.foreach([&](MaskTree::LeafNodeType& leaf, size_t) {
        const auto acc = d.getConstAccessor();
        float v[9][9][9];
        gatherBlock(acc, leaf.origin(), v);
        // the min and max of each 2x2x2 cell, separably: along z, then y, then x
        float lz[9][9][8], hz[9][9][8], ly[9][8][8], hy[9][8][8];
        for (int x = 0; x < 9; ++x)
            for (int y = 0; y < 9; ++y)
                for (int z = 0; z < 8; ++z) {
                    lz[x][y][z] = std::min(v[x][y][z], v[x][y][z + 1]);
                    hz[x][y][z] = std::max(v[x][y][z], v[x][y][z + 1]);
                }
        for (int x = 0; x < 9; ++x)
            for (int y = 0; y < 8; ++y)
                for (int z = 0; z < 8; ++z) {
                    ly[x][y][z] = std::min(lz[x][y][z], lz[x][y + 1][z]);
                    hy[x][y][z] = std::max(hz[x][y][z], hz[x][y + 1][z]);
                }
        const bool whole = !region || region->cells.isInside(leaf.getNodeBoundingBox());
        for (Index i = 0; i < MaskTree::LeafNodeType::SIZE; ++i) {
            if (leaf.isValueOn(i)) continue; // from an active tile
            const int x = int(i >> 6), y = int((i >> 3) & 7), z = int(i & 7);
            if (!whole && !region->cells.isInside(leaf.origin().offsetBy(x, y, z))) continue; // another part's cell
            const float lo = std::min(ly[x][y][z], ly[x + 1][y][z]), hi = std::max(hy[x][y][z], hy[x + 1][y][z]);
            if (table.anyVisible(lo, hi)) leaf.setValueOn(i);
        }
        if (sink && !leaf.isEmpty()) sink(leaf.origin(), v); // a leaf pruneInactive keeps
    });
    tools::pruneInactive(ot);
    if (ot.activeTileCount() != 0) throw Error("internal: the occupancy tree holds active tiles");
    return occ;
}

} // namespace exshade::render
