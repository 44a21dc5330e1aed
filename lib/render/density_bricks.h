// exshade/render/density_bricks.h — the density around each occupancy leaf, as one dense block.
// Contract: for every leaf of an occupancy tree (render/occupancy.h), the 9^3 density voxels its
// 8^3 cells blend (render/block.h), copied from the density grid: a sample whose cell lies in that
// leaf reads its 8 voxels at fixed offsets in one block, with no tree access and no special case
// at the leaf's faces. The values are the grid's own, so a trilinear sample from a brick equals
// the same sample through the tree (Trilinear), bit for bit. find() maps a leaf origin to its
// block (a hash lookup, made once per leaf a ray enters). Built from the blocks the occupancy
// build gathers anyway (Collector, fed by buildOccupancy's sink), or by gathering them again
// (the constructor from a tree); read-only afterwards. Costs 2916 bytes per occupancy leaf, so
// only leaves that can be visible pay; bricks that would pass `maxBytes` are not built (empty():
// the marcher reads the tree instead).
#pragma once
#include "render/occupancy.h"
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
        /// The bricks of every block kept; empty if more than maxBytes were offered, or none.
        DensityBricks finish();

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

    /// The block of the occupancy leaf at `origin`, or null (no such leaf, or no bricks built).
    const float* find(const openvdb::Coord& origin) const
    {
        const auto it = mIndex.find(origin);
        return it == mIndex.end() ? nullptr : mValues.get() + size_t(it->second) * kSize;
    }

    /// The trilinear sample at index-space (x, y, z), whose cell ijk = floor(p) lies in the leaf
    /// of block `b` at `origin`; false (nothing written) when the cell lies outside that leaf.
    static bool sample(const float* b, const openvdb::Coord& origin, const openvdb::Coord& ijk, float x, float y, float z,
                       float& out)
    {
        const unsigned lx = unsigned(ijk[0] - origin[0]), ly = unsigned(ijk[1] - origin[1]), lz = unsigned(ijk[2] - origin[2]);
        if ((lx | ly | lz) > 7u) return false;
        const float* d = b + (lx * kSide + ly) * kSide + lz;
        constexpr int X = kSide * kSide, Y = kSide;
        const float c[8] = {d[0], d[1], d[Y], d[Y + 1], d[X], d[X + 1], d[X + Y], d[X + Y + 1]};
        // the same arithmetic as Trilinear (render/sampler.h), so the same float
        const float u = x - float(ijk[0]), v = y - float(ijk[1]), w = z - float(ijk[2]);
        const float c00 = c[0] + (c[1] - c[0]) * w, c01 = c[2] + (c[3] - c[2]) * w;
        const float c10 = c[4] + (c[5] - c[4]) * w, c11 = c[6] + (c[7] - c[6]) * w;
        const float c0 = c00 + (c01 - c00) * v, c1 = c10 + (c11 - c10) * v;
        out = c0 + (c1 - c0) * u;
        return true;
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
    std::unordered_map<openvdb::Coord, uint32_t, OriginHash> mIndex;
    size_t mCount = 0;
};

} // namespace exshade::render
