// exshade/render/march/block.h — the 9^3 voxels an 8^3 block of cells blends.
// Contract: the cells of the leaf-aligned 8^3 block at `origin` (origin a multiple of 8) blend
// the voxels origin + [0, 9)^3: the block itself and one voxel into its seven positive
// neighbours. gatherBlock reads them from the leaves' buffers; where a block has no leaf, its
// voxels all hold one value (a tile's or the background), read once. v[x][y][z] is the voxel at
// origin + (x, y, z).
#pragma once
#include <openvdb/openvdb.h>

namespace exshade::render {

template<typename AccT, typename ValueT>
inline void gatherBlock(const AccT& acc, const openvdb::Coord& origin, ValueT (&v)[9][9][9])
{
    for (int n = 0; n < 8; ++n) {
        const int dx = (n >> 2) & 1, dy = (n >> 1) & 1, dz = n & 1;
        const openvdb::Coord o = origin.offsetBy(8 * dx, 8 * dy, 8 * dz);
        const int x0 = dx ? 8 : 0, x1 = dx ? 9 : 8, y0 = dy ? 8 : 0, y1 = dy ? 9 : 8, z0 = dz ? 8 : 0, z1 = dz ? 9 : 8;
        if (const auto* leaf = acc.probeConstLeaf(o)) {
            const auto* d = leaf->buffer().data();
            for (int x = x0; x < x1; ++x)
                for (int y = y0; y < y1; ++y)
                    for (int z = z0; z < z1; ++z) v[x][y][z] = d[((x - x0) << 6) | ((y - y0) << 3) | (z - z0)];
        } else {
            const ValueT c = acc.getValue(o);
            for (int x = x0; x < x1; ++x)
                for (int y = y0; y < y1; ++y)
                    for (int z = z0; z < z1; ++z) v[x][y][z] = c;
        }
    }
}

} // namespace exshade::render
