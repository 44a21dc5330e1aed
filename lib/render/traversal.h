// exshade/render/traversal.h — one ray's walk over its sample lattice through the occupancy tree.
// Contract: a ray in index space, p(t) = o + t d, samples at t_k = k dt for k in [k0, k1] (one
// lattice per ray, fixed by the eye, so skipping changes the work and never the image). next()
// returns, in increasing order, exactly the k whose cell floor(p(t_k)) is active in the
// occupancy tree (render/occupancy.h): every non-empty cell the ray samples is visited, no empty
// one is. In the style of NanoVDB's HDDA it walks the tree incrementally: inside the current
// leaf a sample costs one bit test (the leaf is kept, not looked up again); a sample that leaves
// it probes the tree once, and when it lands in a missing node of any level (8^3, 128^3,
// 4096^3) the walk jumps to the last lattice point safely inside that node in one step. The tree
// must hold no active tiles (buildOccupancy guarantees it). With a LeafMap of the same tree (and
// bricks), entering a leaf reads the map instead of the tree, and a missing leaf is jumped as its
// 8^3 node, or as its 32^3 block when the map's coarse level has no leaf there: the same samples,
// fewer instructions. One walker per thread (it owns an accessor); begin() starts a ray.
#pragma once
#include "render/density_bricks.h"
#include "render/leaf_map.h"
#include "render/sampler.h"
#include <openvdb/openvdb.h>
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace exshade::render {

class LatticeWalk {
public:
    /// With `bricks` (built for this occupancy, not empty), brick() is the current leaf's block.
    /// With `map` (built from this occupancy and these bricks, not empty), leaves are found through it.
    explicit LatticeWalk(const openvdb::MaskTree& occupancy, const DensityBricks* bricks = nullptr,
                         const LeafMap* map = nullptr)
        : mAcc(occupancy), mBricks(bricks && !bricks->empty() ? bricks : nullptr),
          mMap(map && !map->empty() ? map : nullptr)
    {
    }

    void begin(const openvdb::Vec3d& origin, const openvdb::Vec3d& dir, double dt, int64_t k0, int64_t k1)
    {
        mO = origin;
        mD = dir;
        for (int a = 0; a < 3; ++a) mInv[a] = dir[a] != 0.0 ? 1.0 / dir[a] : 0.0;
        mDt = dt;
        mK = k0;
        mK1 = k1;
    }

    /// The next lattice index whose cell is active, and its index-space point; false past k1.
    /// Inline: a sample in the current leaf costs a few instructions; leaving the leaf (a probe,
    /// perhaps a jump) is out of line.
    EXSHADE_ALWAYS_INLINE bool next(int64_t& k, openvdb::Vec3d& p)
    {
        while (mK <= mK1) {
            const openvdb::Vec3d q = mO + (double(mK) * mDt) * mD;
            const openvdb::Coord ijk(fastFloor(q[0]), fastFloor(q[1]), fastFloor(q[2]));
            if (mLeaf && (ijk & ~7) == mLeafOrigin) {
                if (mLeaf->isValueOn(ijk)) {
                    k = mK++;
                    p = q;
                    return true;
                }
                ++mK; // an empty cell: the next sample
                continue;
            }
            enterLeaf(ijk);
        }
        return false;
    }

    uint64_t jumps() const { return mJumps; }
    /// The density block of the leaf of the last sample next() returned (null without bricks),
    /// and its brick number (-1 without).
    const float* brick() const { return mBrickNo < 0 ? nullptr : mBricks->block(mBrickNo); }
    int32_t brickNumber() const { return mBrickNo; }
    const openvdb::Coord& leafOrigin() const { return mLeafOrigin; }

private:
    /// The sample at mK left the current leaf: probe the tree at its cell; in a missing node,
    /// jump across it (mK moves past the node's last lattice point), else make its leaf current.
    EXSHADE_NOINLINE void enterLeaf(const openvdb::Coord& ijk)
    {
        if (mMap) {
            const int32_t i = mMap->slot(ijk);
            if (i >= 0) {
                mLeaf = mMap->leaf(i);
                mLeafOrigin = mLeaf->origin();
                if (mBricks) mBrickNo = i; // the map numbers leaves as the bricks do
                return;
            }
            mLeaf = nullptr;
            // an empty 32^3 block may lie in a larger missing node (wide, sparse scenes): ask the tree then
            jumpNode(ijk, mMap->coarseEmpty(ijk) ? std::max(32, treeNodeSide(ijk)) : 8);
            ++mK;
            return;
        }
        mLeaf = mAcc.probeConstLeaf(ijk);
        if (mLeaf) {
            mLeafOrigin = mLeaf->origin();
            if (mBricks) mBrickNo = mBricks->number(mLeafOrigin);
            return;
        }
        jumpAcross(ijk); // a missing node (the tree holds no active tiles)
        ++mK;
    }

    void jumpAcross(const openvdb::Coord& ijk) { jumpNode(ijk, treeNodeSide(ijk)); }

    /// The side of the tree's deepest node holding ijk (8 for a missing leaf in a present node).
    int treeNodeSide(const openvdb::Coord& ijk)
    {
        static constexpr int kDims[5] = {4096, 4096, 128, 8, 1}; // by getValueDepth + 1
        return kDims[mAcc.getValueDepth(ijk) + 1];
    }

    /// Moves mK to the last lattice point inside the empty, D-aligned cube holding ijk.
    void jumpNode(const openvdb::Coord& ijk, int D)
    {
        double te = INFINITY; // where the ray leaves the empty node
        for (int a = 0; a < 3; ++a) {
            const double c0 = double(ijk[a] & ~(D - 1));
            if (mD[a] > 0) te = std::min(te, (c0 + D - mO[a]) * mInv[a]);
            else if (mD[a] < 0) te = std::min(te, (c0 - mO[a]) * mInv[a]);
        }
        // the last lattice point safely inside the node; the loop's ++ steps past it
        const int64_t kk = int64_t(std::floor(te / mDt - 0.01));
        if (kk > mK) mK = kk;
        ++mJumps;
    }

    openvdb::tree::ValueAccessor<const openvdb::MaskTree> mAcc;
    const DensityBricks* mBricks;
    const LeafMap* mMap;
    const openvdb::MaskTree::LeafNodeType* mLeaf = nullptr;
    int32_t mBrickNo = -1;
    openvdb::Coord mLeafOrigin;
    openvdb::Vec3d mO, mD, mInv;
    double mDt = 1.0;
    int64_t mK = 0, mK1 = -1;
    uint64_t mJumps = 0;
};

} // namespace exshade::render
