// exshade/render/scene/leaf_map.h — a dense index of an occupancy tree's leaves, for the lattice walk.
// Contract: over the box of the occupancy's leaves (in leaf units, origin >> 3), slot(L) is the
// number of the leaf at origin 8 L, or -1 where there is none (also outside the box); words(i)
// is a copy of that leaf's value mask. Leaves are numbered as the DensityBricks given (brick i is leaf i), or in the tree's
// order without bricks. coarseEmpty(ijk) is true when the absolute 32^3 block holding voxel ijk
// holds no leaf; emptyRadius(ijk) is how many slots on every side of an empty slot are empty
// too (up to 7); forwardCube(ijk, forward, lo) is the largest empty cube (up to 16 slots a side)
// that reaches ahead of a ray from its slot, for each of the 8 octants of directions, found from
// summed leaf counts when the map is built (a table read when walking). A walk entering a
// leaf then reads two arrays instead of probing the tree and hashing the brick's origin, and a
// walk in an empty slot can jump a whole empty cube around or ahead of it. Not built (empty())
// for an empty tree or a box of more than kMaxSlots slots (a sparse volume spread wide): the walk
// probes the tree then. Read-only after construction; 5 bytes a slot and 64 a leaf (its mask's
// copy, beside the 5.8 KB of its density brick and record indices), and 4 more a
// slot for the forward cubes, built with the radii only up to kMaxRadiusSlots slots (2^21: 19 MB
// of slot tables at most; the summed counts, about 4 bytes a slot more, only while building).
#pragma once
#include "render/scene/density_bricks.h"
#include <openvdb/openvdb.h>
#include <algorithm>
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

    bool empty() const { return mWords.empty(); }

    /// The number of the leaf holding voxel ijk, or -1.
    int32_t slot(const openvdb::Coord& ijk) const
    {
        const unsigned x = unsigned((ijk[0] >> 3) - mLo[0]), y = unsigned((ijk[1] >> 3) - mLo[1]),
                       z = unsigned((ijk[2] >> 3) - mLo[2]); // modular: negative is out of range
        if (x >= mDim[0] || y >= mDim[1] || z >= mDim[2]) return -1;
        return mSlots[(size_t(x) * mDim[1] + y) * mDim[2] + z];
    }
    /// Leaf i's value mask as its 8 words (word x: the voxels of local x, bit (y << 3) | z), a
    /// copy kept in one array in leaf order: a walk entering a leaf reads 64 bytes of it rather
    /// than chasing the leaf's pointer.
    const uint64_t* words(int32_t i) const { return mWords.data() + size_t(i) * 8; }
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
    /// For voxel ijk in a slot without a leaf, inside the map's box: the largest cube of side n
    /// slots (n a power of two up to kMaxForward; 1: the slot alone) that holds that slot in its
    /// corner facing away from `forward` (per axis: true, the cube extends to larger slots from
    /// it; false, to smaller) and no leaf (slots outside the box hold none), with its lowest slot
    /// in lo (absolute, in leaf units). A ray moving that way crosses up to n slots of it, against
    /// about r + 1/2 of the cube of emptyRadius r centred on the slot. 0 when not built (more
    /// than kMaxRadiusSlots slots) or outside the box.
    int forwardCube(const openvdb::Coord& ijk, const bool forward[3], openvdb::Coord& lo) const
    {
        return forwardCube(ijk, octant(forward), lo);
    }
    /// The same for the octant octant(forward): one table read (the sides are found when the
    /// map is built, for every empty slot and octant).
    int forwardCube(const openvdb::Coord& ijk, int octant, openvdb::Coord& lo) const
    {
        const int s[3] = {(ijk[0] >> 3) - mLo[0], (ijk[1] >> 3) - mLo[1], (ijk[2] >> 3) - mLo[2]};
        if (mForward.empty()) return 0;
        for (int a = 0; a < 3; ++a)
            if (unsigned(s[a]) >= mDim[a]) return 0;
        const uint32_t sides = mForward[(size_t(s[0]) * mDim[1] + size_t(s[1])) * mDim[2] + size_t(s[2])];
        const int n = 1 << ((sides >> (3 * octant)) & 7u);
        for (int a = 0; a < 3; ++a) lo[a] = mLo[a] + ((octant >> (2 - a)) & 1 ? s[a] : s[a] - n + 1);
        return n;
    }
    /// The octant number of a direction's signs (per axis: true, toward larger slots).
    static int octant(const bool forward[3]) { return (int(forward[0]) << 2) | (int(forward[1]) << 1) | int(forward[2]); }
    /// forwardCube's largest side: 32 measured no fewer jumps than 16 on Colin27
    static constexpr int kMaxForward = 16;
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
    void buildForward();
    std::vector<int32_t> mSlots;
    std::vector<uint8_t> mCoarse;
    std::vector<uint8_t> mRadius; ///< emptyRadius per slot (empty: not built)
    /// per slot, forwardCube's log2 side for octant o in bits [3o, 3o + 3) (empty: not built)
    std::vector<uint32_t> mForward;
    std::vector<uint64_t> mWords; ///< 8 a leaf, in leaf order
    int mLo[3] = {0, 0, 0}, mCoarseLo[3] = {0, 0, 0};
    unsigned mDim[3] = {0, 0, 0}, mCoarseDim[3] = {0, 0, 0};
};

} // namespace exshade::render
