// exshade/render/march/block_source.h — where the skipping walk reads a leaf's density block.
// Contract: when the walk enters an occupancy leaf, block() becomes that leaf's 9^3 density block
// (scene/density_bricks.h: the leaf's 8^3 voxels and the +1 faces a trilinear cell reads), from
// one of two sources chosen per scene at run time: the scene's bricks, built for this occupancy
// (number() is the brick's number), or, when they were over their budget, a block gathered from
// the density tree as the leaf is entered (march/block.h: the same values the bricks hold), kept
// in a small direct-mapped cache of the leaves entered lately (neighbouring rays enter the same
// ones; number() is then -1). So the image does not depend on the source. One per thread.
#pragma once
#include "render/march/block.h"
#include "render/scene/density_bricks.h"
#include "common/inline.h"
#include <openvdb/openvdb.h>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace exshade::render {

class BlockSource {
public:
    /// `bricks` are used when they hold a block for every one of the occupancy's `leafCount`
    /// leaves; else, with `density`, blocks are gathered from it; with neither, block() is null.
    BlockSource(const DensityBricks* bricks, size_t leafCount, const openvdb::FloatTree* density)
    {
        if (bricks && !bricks->empty() && bricks->count() == leafCount) mBricks = bricks;
        if (density && !mBricks) {
            mDensity.emplace(*density);
            mCache.reset(new Block[kCacheSlots]);
            mCacheOrigin.assign(kCacheSlots, openvdb::Coord(1)); // never a leaf's origin (a multiple of 8)
        }
    }
    bool bricked() const { return mBricks != nullptr; }

    /// The leaf at `origin`, numbered `number` as the bricks are (LeafMap's slot), is entered.
    EXSHADE_ALWAYS_INLINE void enter(int32_t number, const openvdb::Coord& origin)
    {
        if (mBricks) {
            mNumber = number;
            mBlock = number < 0 ? nullptr : mBricks->block(number);
        } else if (mDensity) {
            gather(origin);
        }
    }
    /// The same for a leaf found in the tree: its brick number looked up by origin.
    EXSHADE_ALWAYS_INLINE void enter(const openvdb::Coord& origin)
    {
        if (mBricks) enter(mBricks->number(origin), origin);
        else if (mDensity) gather(origin);
    }

    /// The entered leaf's 9^3 block (null before any, or with no source), and its brick number
    /// (-1 for a gathered block).
    const float* block() const { return mBlock; }
    int32_t number() const { return mNumber; }

private:
    /// The block of the leaf at `origin`, from the cache or gathered into it.
    EXSHADE_NOINLINE void gather(const openvdb::Coord& o)
    {
        const uint32_t h = (uint32_t(o[0] >> 3) * 73856093u) ^ (uint32_t(o[1] >> 3) * 19349663u) ^ (uint32_t(o[2] >> 3) * 83492791u);
        const size_t slot = h & uint32_t(kCacheSlots - 1);
        if (mCacheOrigin[slot] != o) {
            gatherBlock(*mDensity, o, mCache[slot]);
            mCacheOrigin[slot] = o;
        }
        mNumber = -1;
        mBlock = &mCache[slot][0][0][0];
    }

    const DensityBricks* mBricks = nullptr;
    int32_t mNumber = -1;
    const float* mBlock = nullptr;
    static constexpr int kCacheSlots = 256; ///< gathered blocks kept (2.9 KB each), direct-mapped by origin
    std::optional<openvdb::tree::ValueAccessor<const openvdb::FloatTree>> mDensity; ///< without bricks
    using Block = float[DensityBricks::kSide][DensityBricks::kSide][DensityBricks::kSide];
    std::unique_ptr<Block[]> mCache;
    std::vector<openvdb::Coord> mCacheOrigin; ///< the origin of the leaf each slot holds
};

} // namespace exshade::render
