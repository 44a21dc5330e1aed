// exshade/render/leaf_map.h — a dense index of an occupancy tree's leaves, for the lattice walk.
// Contract: over the box of the occupancy's leaves (in leaf units, origin >> 3), slot(L) is the
// number of the leaf at origin 8 L, or -1 where there is none (also outside the box); leaf(i) is
// that leaf. Leaves are numbered as the DensityBricks given (brick i is leaf i), or in the tree's
// order without bricks. coarseEmpty(ijk) is true when the absolute 32^3 block holding voxel ijk
// holds no leaf; emptyRadius(ijk) is how many slots on every side of an empty slot are empty
// too (up to 7). A walk entering a leaf then reads two arrays instead of probing the tree and
// hashing the brick's origin, and a walk in an empty slot can jump the whole empty cube around
// it. Not built (empty()) for an empty tree or a box of more than kMaxSlots slots (a sparse
// volume spread wide): the walk probes the tree then. Read-only after construction; 5 bytes a
// slot (a few hundred KB on a head scan at 0.5 mm; the radii only up to kMaxRadiusSlots slots).
#pragma once
#include "render/density_bricks.h"
#include <openvdb/openvdb.h>
#include <cstdint>
#include <vector>

namespace exshade::render {

class LeafMap {
public:
    using Leaf = openvdb::MaskTree::LeafNodeType;
    static constexpr size_t kMaxSlots = size_t(1) << 24;

    LeafMap() = default;
    /// `bricks`: the occupancy's bricks (every leaf has one) or empty.
    LeafMap(const openvdb::MaskTree& occupancy, const DensityBricks& bricks);

    bool empty() const { return mLeaves.empty(); }

    /// The number of the leaf holding voxel ijk, or -1.
    int32_t slot(const openvdb::Coord& ijk) const
    {
        const unsigned x = unsigned((ijk[0] >> 3) - mLo[0]), y = unsigned((ijk[1] >> 3) - mLo[1]),
                       z = unsigned((ijk[2] >> 3) - mLo[2]); // modular: negative is out of range
        if (x >= mDim[0] || y >= mDim[1] || z >= mDim[2]) return -1;
        return mSlots[(size_t(x) * mDim[1] + y) * mDim[2] + z];
    }
    const Leaf* leaf(int32_t i) const { return mLeaves[size_t(i)]; }
    /// For voxel ijk in a slot without a leaf: the largest r <= kMaxRadius such that the cube of
    /// (2r + 1)^3 slots centred on its slot holds no leaf (slots outside the box hold none); 0 for
    /// a slot with a leaf, outside the box, or when the radii were not built (more than
    /// kMaxRadiusSlots slots). A walk in an empty slot may jump that whole cube.
    int emptyRadius(const openvdb::Coord& ijk) const
    {
        const unsigned x = unsigned((ijk[0] >> 3) - mLo[0]), y = unsigned((ijk[1] >> 3) - mLo[1]),
                       z = unsigned((ijk[2] >> 3) - mLo[2]);
        if (mRadius.empty() || x >= mDim[0] || y >= mDim[1] || z >= mDim[2]) return 0;
        return mRadius[(size_t(x) * mDim[1] + y) * mDim[2] + z];
    }
    static constexpr int kMaxRadius = 7;
    static constexpr size_t kMaxRadiusSlots = size_t(1) << 21;
    /// True when the absolute 32^3 block (ijk >> 5) holding voxel ijk has no leaf.
    bool coarseEmpty(const openvdb::Coord& ijk) const
    {
        const unsigned x = unsigned((ijk[0] >> 5) - mCoarseLo[0]), y = unsigned((ijk[1] >> 5) - mCoarseLo[1]),
                       z = unsigned((ijk[2] >> 5) - mCoarseLo[2]);
        if (x >= mCoarseDim[0] || y >= mCoarseDim[1] || z >= mCoarseDim[2]) return true;
        return mCoarse[(size_t(x) * mCoarseDim[1] + y) * mCoarseDim[2] + z] == 0;
    }

private:
    void buildRadii();

    std::vector<int32_t> mSlots;
    std::vector<uint8_t> mCoarse;
    std::vector<uint8_t> mRadius; ///< emptyRadius per slot (empty: not built)
    std::vector<const Leaf*> mLeaves;
    int mLo[3] = {0, 0, 0}, mCoarseLo[3] = {0, 0, 0};
    unsigned mDim[3] = {0, 0, 0}, mCoarseDim[3] = {0, 0, 0};
};

} // namespace exshade::render
