#include "render/scene/density_bricks.h"
#include "render/march/block.h"
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <vector>

namespace exshade::render {

using namespace openvdb;

DensityBricks::DensityBricks(const FloatGrid& density, const MaskTree& occupancy, size_t maxBytes)
{
    std::vector<Coord> origins;
    if (occupancy.leafCount() == 0 || occupancy.leafCount() > maxBytes / (kSize * sizeof(float))) return;
    origins.reserve(occupancy.leafCount());
    for (auto it = occupancy.cbeginLeaf(); it; ++it) origins.push_back(it->origin());
    mValues.reset(new float[origins.size() * kSize]); // every block is written below
    tbb::parallel_for(tbb::blocked_range<size_t>(0, origins.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
        const auto acc = density.getConstAccessor();
        float v[kSide][kSide][kSide];
        for (size_t i = r.begin(); i != r.end(); ++i) {
            gatherBlock(acc, origins[i], v);
            std::copy(&v[0][0][0], &v[0][0][0] + kSize, mValues.get() + i * kSize);
        }
    });
    mIndex.reserve(origins.size());
    for (size_t i = 0; i < origins.size(); ++i) mIndex.emplace(origins[i], uint32_t(i));
    mCount = origins.size();
    mOrigins = std::move(origins);
}

BlockSink DensityBricks::Collector::sink()
{
    return [this](const Coord& origin, const float (&block)[kSide][kSide][kSide]) {
        if (mOffered.fetch_add(1, std::memory_order_relaxed) >= mMax) return; // too many: finish() builds none
        Part& p = mParts.local();
        p.origins.push_back(origin);
        p.values.insert(p.values.end(), &block[0][0][0], &block[0][0][0] + kSize);
    };
}

DensityBricks DensityBricks::Collector::finish()
{
    DensityBricks b;
    const size_t n = mOffered.load();
    if (n == 0 || n > mMax) {
        mParts.clear();
        return b;
    }
    b.mValues.reset(new float[n * kSize]);
    b.mIndex.reserve(n);
    size_t i = 0;
    for (Part& p : mParts) {
        std::copy(p.values.begin(), p.values.end(), b.mValues.get() + i * kSize);
        for (const Coord& o : p.origins) b.mIndex.emplace(o, uint32_t(i++));
        b.mOrigins.insert(b.mOrigins.end(), p.origins.begin(), p.origins.end());
        std::vector<float>().swap(p.values); // each part freed once copied: the peak stays near one copy
        std::vector<Coord>().swap(p.origins);
    }
    b.mCount = i;
    return b;
}

} // namespace exshade::render
