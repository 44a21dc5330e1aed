// exshade/render/march/sampler.h — trilinear reconstruction in a grid's index space.
// Contract: voxel centres sit at integer index coordinates (OpenVDB's convention); the sample at
// p blends the 8 voxels floor(p) + {0,1}^3. One Sampler per thread (it owns an accessor).
// When the 2x2x2 cell lies inside one leaf, it reads the leaf's buffer directly.
#pragma once
#include <openvdb/openvdb.h>
#include <cmath>
#include <cstdint>
#include <vector>

#include "common/inline.h"

namespace exshade::render {

/// floor() to int without a libm call (valid for |x| < 2^31).
inline int fastFloor(float x)
{
    const int i = int(x);
    return i - (float(i) > x);
}

/// The cell a sample at (x, y, z) blends: the voxel floor(p).
inline openvdb::Coord cellOf(float x, float y, float z) { return {fastFloor(x), fastFloor(y), fastFloor(z)}; }

/// The 8 voxels of the cell at ijk, c[(dx << 2) | (dy << 1) | dz]. A cell inside one leaf reads
/// the leaf's buffer directly; a cell inside an 8^3 block without a leaf holds that block's one
/// value (a tile's or the background); a cell across leaves reads its voxels one by one.
template<typename AccT, typename ValueT>
inline void fetchCell(AccT& acc, const openvdb::Coord& ijk, ValueT c[8])
{
    const int lx = ijk[0] & 7, ly = ijk[1] & 7, lz = ijk[2] & 7;
    if (lx < 7 && ly < 7 && lz < 7) {
        if (const auto* leaf = acc.probeConstLeaf(ijk)) {
            const ValueT* d = leaf->buffer().data() + ((lx << 6) | (ly << 3) | lz);
            c[0] = d[0]; c[1] = d[1]; c[2] = d[8]; c[3] = d[9];
            c[4] = d[64]; c[5] = d[65]; c[6] = d[72]; c[7] = d[73];
        } else {
            const ValueT v = acc.getValue(ijk);
            for (int k = 0; k < 8; ++k) c[k] = v;
        }
        return;
    }
    for (int k = 0; k < 8; ++k) c[k] = acc.getValue(ijk.offsetBy((k >> 2) & 1, (k >> 1) & 1, k & 1));
}

/// The trilinear blend of a cell's 8 values c[(dx << 2) | (dy << 1) | dz] at fractional position
/// (u, v, w): the one expression every float sampler uses, so they agree bit for bit.
template<typename ValueT>
inline ValueT blendCell(const ValueT c[8], float u, float v, float w)
{
    const ValueT c00 = c[0] + (c[1] - c[0]) * w, c01 = c[2] + (c[3] - c[2]) * w;
    const ValueT c10 = c[4] + (c[5] - c[4]) * w, c11 = c[6] + (c[7] - c[6]) * w;
    const ValueT c0 = c00 + (c01 - c00) * v, c1 = c10 + (c11 - c10) * v;
    return c0 + (c1 - c0) * u;
}

/// Trilinear reconstruction; consecutive samples in the same cell reuse its 8 values (a ray at
/// step 0.5 voxel takes one to two samples in each cell it crosses).
template<typename GridT>
class Trilinear {
public:
    using TreeT = typename GridT::TreeType;
    using ValueT = typename GridT::ValueType;

    explicit Trilinear(const GridT& grid) : mAcc(grid.tree()) {}

    EXSHADE_ALWAYS_INLINE ValueT operator()(float x, float y, float z)
    {
        const openvdb::Coord ijk = cellOf(x, y, z);
        return (*this)(ijk, x - float(ijk[0]), y - float(ijk[1]), z - float(ijk[2]));
    }
    /// The sample in cell ijk at fractions (u, v, w) in [0, 1).
    EXSHADE_ALWAYS_INLINE ValueT operator()(const openvdb::Coord& ijk, float u, float v, float w)
    {
        if (ijk != mCell) {
            fetchCell(mAcc, ijk, mC);
            mCell = ijk;
        }
        return blendCell(mC, u, v, w);
    }

private:
    openvdb::tree::ValueAccessor<const TreeT> mAcc;
    openvdb::Coord mCell{INT32_MIN, INT32_MIN, INT32_MIN}; ///< the cell mC holds (none yet)
    ValueT mC[8];
};

} // namespace exshade::render
