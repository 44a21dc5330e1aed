// exshade/render/scene/density_bricks.h — the density around each occupancy leaf, as one dense block.
// Contract: for every leaf of an occupancy tree (render/scene/occupancy.h), the 9^3 density voxels its
// 8^3 cells blend (render/march/block.h), copied from the density grid: a sample whose cell lies in that
// leaf reads its 8 voxels at fixed offsets in one block, with no tree access and no special case
// at the leaf's faces. The values are the grid's own, so a trilinear sample from a brick equals
// the same sample through the tree (Trilinear), bit for bit. find() maps a leaf origin to its
// block (a hash lookup, made once per leaf a ray enters). Built from the blocks the occupancy
// build gathers anyway (Collector, fed by buildOccupancy's sink), or by gathering them again
// (the constructor from a tree); read-only afterwards. Costs 2916 bytes per occupancy leaf, so
// only leaves that can be visible pay; bricks that would pass `maxBytes` are not built (empty():
// the lattice walk then gathers each leaf's block as it enters it, render/march/walk.h).
#pragma once
#include "render/scene/occupancy.h"
#include "render/march/sampler.h"
#include <openvdb/openvdb.h>
#include <tbb/enumerable_thread_specific.h>
#include <atomic>
#include <vector>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <unordered_map>

namespace exshade::render {

class DensityBricks {
public:
    static constexpr int kSide = 9, kSize = kSide * kSide * kSide;

    DensityBricks() = default;
    /// Gathers the block of every leaf of `occupancy` from `density`.
    DensityBricks(const openvdb::FloatGrid& density, const openvdb::MaskTree& occupancy, size_t maxBytes);

    /// Keeps the blocks handed to sink() (from any thread) up to maxBytes; finish() makes the bricks.
    class Collector {
    public:
        explicit Collector(size_t maxBytes) : mMax(maxBytes / (kSize * sizeof(float))) {}
        BlockSink sink();
        /// The bricks of every block kept (releasing the collector's copies); empty if more than
        /// maxBytes were offered (overflowed()), or none.
        DensityBricks finish();
        bool overflowed() const { return mOffered.load() > mMax; }

    private:
        struct Part {
            std::vector<openvdb::Coord> origins;
            std::vector<float> values;
        };
        tbb::enumerable_thread_specific<Part> mParts;
        std::atomic<size_t> mOffered{0};
        size_t mMax;
    };

    bool empty() const { return mCount == 0; }
    size_t count() const { return mCount; }
    size_t bytes() const { return mCount * kSize * sizeof(float); }

    /// The number of the brick of the occupancy leaf at `origin`, or -1 (no such leaf, or no
    /// bricks built). Bricks are numbered 0 .. count() - 1; origin(i) is brick i's leaf.
    int32_t number(const openvdb::Coord& origin) const
    {
        const auto it = mIndex.find(origin);
        return it == mIndex.end() ? -1 : int32_t(it->second);
    }
    const float* block(int32_t i) const { return mValues.get() + size_t(i) * kSize; }
    const openvdb::Coord& origin(int32_t i) const { return mOrigins[size_t(i)]; }
    /// The block of the occupancy leaf at `origin`, or null.
    const float* find(const openvdb::Coord& origin) const
    {
        const int32_t i = number(origin);
        return i < 0 ? nullptr : block(i);
    }
    /// The offset in a block of cell ijk of the leaf at `origin`, or -1 when the cell lies
    /// outside that leaf. The cell's 8 voxels are at the offset plus kCorner[0 .. 7].
    static int offset(const openvdb::Coord& origin, const openvdb::Coord& ijk)
    {
        const unsigned lx = unsigned(ijk[0]) - unsigned(origin[0]), ly = unsigned(ijk[1]) - unsigned(origin[1]),
                       lz = unsigned(ijk[2]) - unsigned(origin[2]); // modular: no signed overflow
        if ((lx | ly | lz) > 7u) return -1;
        return int((lx * kSide + ly) * kSide + lz);
    }
    /// offset(origin, ijk), unless `known` (a caller's offset of ijk in that leaf, or -1) says it.
    static int offset(const openvdb::Coord& origin, const openvdb::Coord& ijk, int known)
    {
        return known >= 0 ? known : offset(origin, ijk);
    }
    /// Corner k = (dx << 2) | (dy << 1) | dz of a cell, as an offset in a block.
    static constexpr int kCorner[8] = {0, 1, kSide, kSide + 1, kSide * kSide, kSide * kSide + 1, kSide * kSide + kSide,
                                       kSide * kSide + kSide + 1};

    /// The trilinear sample at index-space (x, y, z), whose cell ijk = floor(p) lies in the leaf
    /// of block `b` at `origin`; false (nothing written) when the cell lies outside that leaf.
    static bool sample(const float* b, const openvdb::Coord& origin, const openvdb::Coord& ijk, float x, float y, float z,
                       float& out)
    {
        if (offset(origin, ijk) < 0) return false;
        out = sampleInLeaf(b, ijk, x - float(ijk[0]), y - float(ijk[1]), z - float(ijk[2]));
        return true;
    }
    /// The sample in cell ijk at fractions (u, v, w), the cell known to lie in block b's leaf
    /// (as every point the lattice walk visits lies in its current leaf): no range check.
    EXSHADE_ALWAYS_INLINE static float sampleInLeaf(const float* b, const openvdb::Coord& ijk, float u, float v, float w)
    {
        return sampleAt(b, ((ijk[0] & 7) * kSide + (ijk[1] & 7)) * kSide + (ijk[2] & 7), u, v, w);
    }
    /// The same, for the cell at `offset` in block b (offset()'s value for a cell in b's leaf).
    EXSHADE_ALWAYS_INLINE static float sampleAt(const float* b, int offset, float u, float v, float w)
    {
        const float* d = b + offset;
        const float c[8] = {d[kCorner[0]], d[kCorner[1]], d[kCorner[2]], d[kCorner[3]],
                            d[kCorner[4]], d[kCorner[5]], d[kCorner[6]], d[kCorner[7]]};
        return blendCell(c, u, v, w); // Trilinear's blend
    }

private:
    struct OriginHash {
        size_t operator()(const openvdb::Coord& o) const
        {
            return size_t((uint64_t(uint32_t(o[0])) * 73856093u) ^ (uint64_t(uint32_t(o[1])) * 19349663u) ^
                          (uint64_t(uint32_t(o[2])) * 83492791u));
        }
    };
    std::unique_ptr<float[]> mValues;
    std::vector<openvdb::Coord> mOrigins;
    std::unordered_map<openvdb::Coord, uint32_t, OriginHash> mIndex;
    size_t mCount = 0;
};

} // namespace exshade::render
