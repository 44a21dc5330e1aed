// exshade/render/shade_cache.h — pre-shading's memory of the voxel shades a thread computed.
// Contract: with pre-shading (RenderOptions::preshade) a sample's shade is the trilinear blend of
// the shades of its cell's 8 voxels, each a function of the voxel's own normal record and the
// frame's light and parameters, instead of the shade of the blended normals (the exact path). A
// voxel's shade is a pair {S, D}: S the shade before the final clamp, D the part the point of
// interest's falloff scales (the scale terms), so shade = clamp(S - (1 - f) D) with the falloff f
// at the sample. A voxel without a record (outside the normal set) has no shade: the blend is over
// the cell's voxels that have one, its weights renormalized, as the exact path's blended gradient
// takes no direction from them. Neighbouring samples share voxels, so each thread keeps the pairs
// it computed in a direct-mapped table keyed by the record's number and the frame's stamp (a
// number none of the 2^32 - 2 render() calls before it used): a hit returns the pair computed
// before, a miss computes and keeps it. A pair depends on its record alone, so hits and misses
// give the same bits: the image does not depend on the thread count, the tile order or the
// table's size. The table belongs to the thread (thread_local, 2^15 entries, 512 KiB, allocated
// on its first frame): no sharing, no atomics, and its memory is touched once per thread, not
// once per frame.
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>

namespace exshade::render {

class ShadeCache {
public:
    static constexpr int kBits = 15;
    static constexpr uint32_t kMask = (uint32_t(1) << kBits) - 1;

    struct Entry {
        int32_t record = -1;
        uint32_t stamp = 0; ///< 0: never written (stamps start at 1)
        float s = 0.0f, d = 0.0f;
    };

    /// A stamp for a new frame: distinct from the 2^32 - 2 before it (a 32-bit count that skips
    /// 0; at 10 frames a second it would repeat after 13 years of one process).
    static uint32_t newFrame()
    {
        static std::atomic<uint32_t> counter{0};
        uint32_t s = counter.fetch_add(1, std::memory_order_relaxed) + 1;
        if (s == 0) s = counter.fetch_add(1, std::memory_order_relaxed) + 1; // skip 0 (never written)
        return s;
    }

    /// This thread's table.
    static Entry* table()
    {
        thread_local std::unique_ptr<Entry[]> t(new Entry[size_t(kMask) + 1]);
        return t.get();
    }
};

} // namespace exshade::render
