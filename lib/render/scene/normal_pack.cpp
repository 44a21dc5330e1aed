#include "render/scene/normal_pack.h"
#include "render/march/block.h"
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include "common/error.h"
#include <openvdb/math/Half.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>
#include "stack/coarsen.h"

namespace exshade::render {

using namespace openvdb;

uint16_t halfBits(float c) { return math::half(c).bits(); }

NormalPack buildNormalPack(const Vec3SGrid& topology, const std::vector<Vec3SGrid::Ptr>& levels, int count, int firstLevel)
{
    if (count < 1 || count > 8 || size_t(count) > levels.size()) throw Error("internal: buildNormalPack: bad level count");
    const auto& l0 = topology;
    // a level on a coarser grid (stack/coarsen.h) is read by trilinear interpolation at each
    // voxel's position in its index space (stack::coarseIndexOf)
    std::vector<int> factor(size_t(count), 1);
    for (int l = 0; l < count; ++l) {
        factor[size_t(l)] = stack::levelFactor(levels[size_t(l)]->transform(), l0.transform());
        if (factor[size_t(l)] == 0) throw Error("stack level '" + levels[size_t(l)]->getName() +
                                                "' is on a grid that is neither the density's nor a coarsening of it");
    }
    NormalPack pack;
    pack.levels = count;
    pack.firstLevel = firstLevel;
    pack.index = Int32Grid::create(-1);
    pack.index->setTransform(l0.transform().copy());
    pack.index->tree().topologyUnion(l0.tree());
    pack.index->tree().voxelizeActiveTiles();
    tree::LeafManager<Int32Tree> leaves(pack.index->tree());
    std::vector<size_t> start(leaves.leafCount() + 1, 0);
    for (size_t i = 0; i < leaves.leafCount(); ++i) start[i + 1] = start[i] + leaves.leaf(i).onVoxelCount();
    pack.voxels = start.back();
    // records are numbered in int32 (the index tree), and the zero record takes number `voxels`
    if (pack.voxels >= size_t(std::numeric_limits<int32_t>::max()))
        throw Error("the normal set has " + std::to_string(pack.voxels) + " voxels, 2^31 - 1 or more: more than the renderer can number");
    // every record is written below; then the zero record (number `voxels`, what a voxel without
    // a record reads) and kPadding more halves, zeroed, so that a reader may load a record in
    // whole 4-half vectors (PackedTrilinear) without reading past the array's end
    const size_t codes = 3 * size_t(count);
    pack.records.reset(new uint16_t[(pack.voxels + 1) * codes + NormalPack::kPadding]);
    std::fill(pack.records.get() + pack.voxels * codes, pack.records.get() + (pack.voxels + 1) * codes + NormalPack::kPadding,
              uint16_t(0));
    std::atomic<bool> bad{false};
    leaves.foreach([&](Int32Tree::LeafNodeType& leaf, size_t li) {
        const Vec3s* src[8] = {};
        std::vector<Vec3SGrid::ConstAccessor> accs;
        for (int l = 0; l < count; ++l) {
            accs.push_back(levels[size_t(l)]->getConstAccessor());
            if (factor[size_t(l)] != 1) continue;
            if (const auto* s = accs.back().probeConstLeaf(leaf.origin())) src[l] = s->buffer().data();
        }
        int32_t next = int32_t(start[li]);
        leaf.fill(-1);
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const Index i = it.pos();
            uint16_t* r = pack.records.get() + size_t(next) * codes;
            for (int l = 0; l < count; ++l) {
                const int f = factor[size_t(l)];
                Vec3s n = f != 1 ? tools::BoxSampler::sample(accs[size_t(l)], stack::coarseIndexOf(it.getCoord(), f))
                          : src[l] ? src[l][i] : accs[size_t(l)].getValue(it.getCoord());
                if (!std::isfinite(n[0]) || !std::isfinite(n[1]) || !std::isfinite(n[2])) {
                    bad = true;
                    n = Vec3s(0.0f);
                }
                // a hand-made stack's long vector keeps its direction (in double: no overflow); a
                // unit normal's rounding is left as it is
                const double len2 = double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2];
                if (len2 > 1.01) n = Vec3s(Vec3d(n) / std::sqrt(len2));
                for (int a = 0; a < 3; ++a) r[3 * l + a] = halfBits(n[a]);
            }
            it.setValue(next++);
        }
    });
    if (bad) throw Error("a normal level of the stack holds a non-finite value: re-make the stack with exshade-prep");
    return pack;
}

void attachBricks(NormalPack& pack, const DensityBricks& bricks)
{
    pack.bricks = 0;
    pack.brickIndices.reset();
    if (!pack.index || bricks.empty()) return;
    const size_t n = bricks.count();
    pack.brickIndices.reset(new int32_t[n * DensityBricks::kSize]); // every block is written below
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16), [&](const tbb::blocked_range<size_t>& r) {
        const auto acc = pack.index->getConstAccessor();
        int32_t v[DensityBricks::kSide][DensityBricks::kSide][DensityBricks::kSide];
        for (size_t i = r.begin(); i != r.end(); ++i) {
            gatherBlock(acc, bricks.origin(int32_t(i)), v);
            std::copy(&v[0][0][0], &v[0][0][0] + DensityBricks::kSize, pack.brickIndices.get() + i * DensityBricks::kSize);
        }
    });
    pack.bricks = n;
}

} // namespace exshade::render
