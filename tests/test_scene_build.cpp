// The scene's built structures, each against a brute-force reference on synthetic data: the
// occupancy tree (render/scene/occupancy.h), the normal pack (render/scene/normal_pack.h) and the
// density bricks (render/scene/density_bricks.h).
#include "render/scene/density_bricks.h"
#include "render/integrate/march_models.h"
#include "render/march/lattice.h"
#include "render/scene/leaf_map.h"
#include "render/scene/normal_pack.h"
#include "render/scene/occupancy.h"
#include "render/scene/transfer_function.h"
#include "render/march/sampler.h"
#include "render/march/walk.h"
#include "common/error.h"
#include "common/lanes.h"
#include <openvdb/math/Half.h>
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

using namespace exshade;
using namespace openvdb;

namespace {

struct Init {
    Init() { openvdb::initialize(); }
} init;

} // namespace

namespace {

/// A random density with leaves, holes, an active tile and values around a visibility threshold.
FloatGrid::Ptr randomDensity(uint32_t seed)
{
    auto g = FloatGrid::create(0.0f);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> c(-40, 40);
    std::uniform_real_distribution<float> v(0.0f, 1.0f);
    auto acc = g->getAccessor();
    for (int n = 0; n < 6000; ++n) acc.setValue(Coord(c(rng), c(rng), c(rng)), v(rng));
    g->tree().addTile(1, Coord(128, 0, 0), 0.9f, true); // an active 128^3 tile, visible
    g->tree().addTile(1, Coord(-256, 0, 0), 0.1f, true); // and one that is not
    return g;
}

render::TransferTable thresholdTable(double lo)
{
    render::TransferFunction tf({{lo, 1, 1, 1, 0}, {lo + 0.1, 1, 1, 1, 1}, {1.0, 1, 1, 1, 1}});
    return render::TransferTable(tf, 0.5);
}

} // namespace

TEST(Occupancy, ACellIsActiveExactlyWhenTheTableCanShowItsEightValues)
{
    for (uint32_t seed : {5u, 6u}) {
        const auto d = randomDensity(seed);
        for (double lo : {0.3, 0.8}) {
            const auto table = thresholdTable(lo);
            const auto occ = render::buildOccupancy(*d, table);
            EXPECT_EQ(occ->tree().activeTileCount(), 0u) << "the walk needs a tree of leaves only";
            auto acc = d->getConstAccessor();
            auto visible = [&](const Coord& ijk) {
                float a = INFINITY, b = -INFINITY;
                for (int k = 0; k < 8; ++k) {
                    const float v = acc.getValue(ijk.offsetBy((k >> 2) & 1, (k >> 1) & 1, k & 1));
                    a = std::min(a, v);
                    b = std::max(b, v);
                }
                return table.anyVisible(a, b);
            };
            // every cell around the data (leaf borders included): the tree agrees with brute force
            size_t active = 0;
            for (int x = -49; x <= 49; ++x)
                for (int y = -49; y <= 49; ++y)
                    for (int z = -49; z <= 49; ++z) {
                        const Coord ijk(x, y, z);
                        ASSERT_EQ(occ->tree().isValueOn(ijk), visible(ijk)) << ijk << " lo " << lo;
                        active += visible(ijk);
                    }
            EXPECT_GT(active, 100u);
            // the visible tile's cells, its border with the background included
            EXPECT_TRUE(occ->tree().isValueOn(Coord(130, 5, 5)));
            EXPECT_TRUE(occ->tree().isValueOn(Coord(127, 5, 5))) << "the cell that reaches into the tile";
            EXPECT_FALSE(occ->tree().isValueOn(Coord(-200, 5, 5))) << "the invisible tile";
            EXPECT_FALSE(occ->tree().isValueOn(Coord(1000, 0, 0)));
        }
    }
}

TEST(Occupancy, AVisibleBackgroundFillsTheActiveBox)
{
    const auto d = randomDensity(9);
    render::TransferFunction tf({{-1.0, 1, 1, 1, 0.5}, {1.0, 1, 1, 1, 1}});
    const auto occ = render::buildOccupancy(*d, render::TransferTable(tf, 0.5));
    const CoordBBox box = d->evalActiveVoxelBoundingBox().expandBy(1);
    EXPECT_EQ(occ->tree().activeVoxelCount(), box.volume());
    EXPECT_EQ(occ->tree().activeTileCount(), 0u);
}

namespace {
/// A random vector in the cube of side 2 / sqrt(3) (so inside the unit ball), each component a
/// half float's value when `half` (as a stack's levels on disk are).
Vec3s randomShortVector(std::mt19937& rng, bool half = false)
{
    std::uniform_real_distribution<float> v(-0.577f, 0.577f);
    Vec3s n(v(rng), v(rng), v(rng));
    if (half)
        for (int a = 0; a < 3; ++a) n[a] = float(math::half(n[a]));
    return n;
}
} // namespace

TEST(NormalPack, EveryRecordHoldsEachLevelsValueAtItsVoxel)
{
    std::vector<Vec3SGrid::Ptr> levels;
    std::mt19937 rng(12);
    std::uniform_int_distribution<int> c(-30, 30);
    for (int l = 0; l < 4; ++l) {
        auto g = Vec3SGrid::create(Vec3s(0.0f));
        auto acc = g->getAccessor();
        std::mt19937 place(99); // the same voxels for every level ...
        std::uniform_int_distribution<int> pc(-30, 30);
        for (int n = 0; n < 3000; ++n) acc.setValue(Coord(pc(place), pc(place), pc(place)), randomShortVector(rng));
        if (l == 2) acc.setValueOff(Coord(200, 0, 0), Vec3s(0.5f)); // ... but level 2 has a leaf level 0 lacks
        if (l == 3) g->tree().prune(); // and level 3 a different layout of its own
        levels.push_back(g);
    }
    for (int count : {1, 3, 4}) {
        const auto pack = render::buildNormalPack(*levels[0], levels, count);
        ASSERT_EQ(pack.levels, count);
        ASSERT_EQ(pack.voxels, levels[0]->activeVoxelCount());
        std::set<int32_t> seen;
        for (auto it = pack.index->tree().cbeginValueOn(); it; ++it) {
            const int32_t i = *it;
            ASSERT_GE(i, 0);
            ASSERT_LT(size_t(i), pack.voxels);
            ASSERT_TRUE(seen.insert(i).second) << "each voxel its own record";
            for (int l = 0; l < count; ++l)
                for (int a = 0; a < 3; ++a) // each component as the half float nearest it
                    ASSERT_EQ(pack.records[(size_t(i) * count + l) * 3 + a],
                              math::half(levels[size_t(l)]->tree().getValue(it.getCoord())[a]).bits())
                        << "level " << l << " at " << it.getCoord();
        }
        EXPECT_EQ(seen.size(), pack.voxels);
        EXPECT_EQ(pack.index->tree().getValue(Coord(500, 500, 500)), -1);
    }
}

namespace {
template<int L>
double worstPackedAgainstTrees(render::PackedTrilinear& packed, std::vector<render::Trilinear<Vec3SGrid>>& trees,
                               const std::vector<Vec3s>& points)
{
    double worst = 0;
    for (const Vec3s& p : points) {
        Vec3s g[L];
        packed.levels<L>(p[0], p[1], p[2], g);
        for (int l = 0; l < L; ++l) worst = std::max(worst, double((g[l] - trees[size_t(l)](p[0], p[1], p[2])).length()));
    }
    return worst;
}
template<int... Ls>
void expectEveryLevelCount(render::PackedTrilinear& packed, std::vector<render::Trilinear<Vec3SGrid>>& trees,
                           const std::vector<Vec3s>& points, std::integer_sequence<int, Ls...>)
{
    // the levels hold half floats' values, which the pack holds exactly: float rounding only
    ([&] { EXPECT_LT(worstPackedAgainstTrees<Ls + 1>(packed, trees, points), 1e-6) << (Ls + 1) << " levels"; }(), ...);
}
} // namespace

TEST(NormalPack, ItsTrilinearSampleOfAnyLevelCountIsEachLevelsOwn)
{
    // 8 levels on one set of voxels (so the pack holds every value the trees do), sampled at
    // random points, the voxels of the pack's last records included
    std::vector<Vec3SGrid::Ptr> levels;
    std::mt19937 rng(31);
    std::uniform_real_distribution<float> pos(-21.0f, 21.0f);
    for (int l = 0; l < 8; ++l) {
        auto g = Vec3SGrid::create(Vec3s(0.0f));
        auto acc = g->getAccessor();
        for (int k = -20; k <= 20; ++k)
            for (int j = -20; j <= 20; ++j)
                for (int i = -20; i <= 20; ++i)
                    if ((i * 5 + j * 3 + k) % 7 != 0) acc.setValue(Coord(i, j, k), randomShortVector(rng, true));
        levels.push_back(g);
    }
    const auto pack = render::buildNormalPack(*levels[0], levels, 8);
    std::vector<render::Trilinear<Vec3SGrid>> trees;
    for (const auto& g : levels) trees.emplace_back(*g);
    std::vector<Vec3s> points;
    for (int n = 0; n < 4000; ++n) points.emplace_back(pos(rng), pos(rng), pos(rng));
    for (float d : {0.0f, 0.3f, 0.7f}) points.emplace_back(19.0f + d, 19.0f + d, 19.0f + d); // the far corner
    render::PackedTrilinear packed(pack);
    expectEveryLevelCount(packed, trees, points, std::make_integer_sequence<int, 8>());
    // packs of 1, 3 and 5 levels, whose last 4-half load runs past a record (into the next, or
    // past the zero record into the padding: ASan holds it inside the array)
    for (int count : {1, 3, 5}) {
        const auto small = render::buildNormalPack(*levels[0], levels, count);
        render::PackedTrilinear p(small);
        std::vector<render::Trilinear<Vec3SGrid>> first(trees.begin(), trees.begin() + count);
        const double worst = count == 1 ? worstPackedAgainstTrees<1>(p, first, points)
                             : count == 3 ? worstPackedAgainstTrees<3>(p, first, points)
                                          : worstPackedAgainstTrees<5>(p, first, points);
        EXPECT_LT(worst, 1e-6) << count << " levels";
    }
}

TEST(NormalPack, AComponentIsTheNearestHalfTiesToEven)
{
    EXPECT_EQ(render::halfBits(1.0f), 0x3c00);
    EXPECT_EQ(render::halfBits(1.0f + std::ldexp(1.0f, -11)), 0x3c00);     // a tie: to the even 1
    EXPECT_EQ(render::halfBits(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3c02); // a tie: to the even 1 + 2^-9
    EXPECT_EQ(render::halfBits(1.0f + 1.5f * std::ldexp(1.0f, -11)), 0x3c01); // nearer 1 + 2^-10
    EXPECT_EQ(render::halfBits(-0.5f), 0xb800);
    EXPECT_EQ(render::halfBits(-0.0f), 0x8000);
    EXPECT_EQ(render::halfBits(std::ldexp(1.0f, -24)), 0x0001); // the smallest subnormal
}

TEST(NormalPack, ALongVectorKeepsItsDirectionAndANonFiniteOneIsRefused)
{
    auto g = Vec3SGrid::create(Vec3s(0.0f));
    g->tree().setValue(Coord(0, 0, 0), Vec3s(0.6f, 0.8f, 0.0f));   // unit
    g->tree().setValue(Coord(1, 0, 0), Vec3s(3.0f, -4.0f, 12.0f)); // 13 long: (3, -4, 12) / 13
    g->tree().setValue(Coord(2, 0, 0), Vec3s(0.0f));               // no direction
    const auto pack = render::buildNormalPack(*g, {g}, 1);
    auto halves = [&](int x) {
        const int32_t i = pack.index->tree().getValue(Coord(x, 0, 0));
        return std::vector<uint16_t>(pack.records.get() + 3 * i, pack.records.get() + 3 * i + 3);
    };
    auto bits = [](double a, double b, double c) {
        return std::vector<uint16_t>{math::half(float(a)).bits(), math::half(float(b)).bits(), math::half(float(c)).bits()};
    };
    EXPECT_EQ(halves(0), bits(0.6f, 0.8f, 0.0));
    EXPECT_EQ(halves(1), bits(3.0f / 13.0f, -4.0f / 13.0f, 12.0f / 13.0f));
    EXPECT_EQ(halves(2), bits(0, 0, 0));
    g->tree().setValue(Coord(3, 0, 0), Vec3s(0.0f, std::nanf(""), 1.0f));
    EXPECT_THROW(render::buildNormalPack(*g, {g}, 1), Error);
    g->tree().setValue(Coord(3, 0, 0), Vec3s(0.0f, INFINITY, 1.0f));
    EXPECT_THROW(render::buildNormalPack(*g, {g}, 1), Error);
}

TEST(NormalPack, HalvesWidenToTheirFloatsWithAndWithoutF16C)
{
    // every finite half, 4 at a time, through the build's widening and the portable one
    size_t checked = 0;
    for (uint32_t b = 0; b < 0x10000u; b += 4) {
        uint16_t h[4];
        for (int k = 0; k < 4; ++k) h[k] = uint16_t(b + uint32_t(k));
        const lanes::F4 fast = render::widenHalves(h), portable = render::widenHalvesPortable(h);
        for (int k = 0; k < 4; ++k) {
            math::half x;
            x.setBits(h[k]);
            if (!x.isFinite()) continue;
            ASSERT_EQ(fast[k], float(x)) << "half bits " << h[k];
            ASSERT_EQ(portable[k], float(x)) << "half bits " << h[k];
            ASSERT_EQ(std::signbit(portable[k]), std::signbit(float(x))) << "half bits " << h[k];
            ++checked;
        }
    }
    EXPECT_EQ(checked, 0x10000u - 2 * 0x400u); // all but the two exponents of inf and NaN
}

TEST(NormalPack, AFloatLevelIsHeldToHalfPrecision)
{
    // a --full-resolution stack's float levels: a blend errs by at most 2^-12 a component
    std::vector<Vec3SGrid::Ptr> levels{Vec3SGrid::create(Vec3s(0.0f))};
    std::mt19937 rng(5);
    auto acc = levels[0]->getAccessor();
    for (int k = -6; k <= 6; ++k)
        for (int j = -6; j <= 6; ++j)
            for (int i = -6; i <= 6; ++i) acc.setValue(Coord(i, j, k), randomShortVector(rng));
    const auto pack = render::buildNormalPack(*levels[0], levels, 1);
    std::vector<render::Trilinear<Vec3SGrid>> trees{render::Trilinear<Vec3SGrid>(*levels[0])};
    std::uniform_real_distribution<float> pos(-6.0f, 6.0f);
    std::vector<Vec3s> points;
    for (int n = 0; n < 2000; ++n) points.emplace_back(pos(rng), pos(rng), pos(rng));
    render::PackedTrilinear packed(pack);
    const double worst = worstPackedAgainstTrees<1>(packed, trees, points);
    EXPECT_LT(worst, std::sqrt(3.0) * std::ldexp(0.577, -11) + 1e-6);
    EXPECT_GT(worst, 1e-6); // the float values were rounded
}

TEST(DensityBricks, EveryOccupancyLeafHasABrickWhoseSamplesAreTheTreesBitForBit)
{
    const auto d = randomDensity(21);
    const auto table = thresholdTable(0.3);
    render::DensityBricks::Collector blocks(size_t(1) << 30);
    const auto occ = render::buildOccupancy(*d, table, blocks.sink());
    const render::DensityBricks collected = blocks.finish();
    const render::DensityBricks gathered(*d, occ->tree(), size_t(1) << 30);
    ASSERT_EQ(collected.count(), occ->tree().leafCount());
    ASSERT_EQ(gathered.count(), occ->tree().leafCount());
    EXPECT_GT(collected.count(), 50u);
    render::Trilinear<FloatGrid> tree(*d);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    size_t samples = 0;
    for (auto it = occ->tree().cbeginLeaf(); it; ++it) {
        const Coord o = it->origin();
        const float* b[2] = {collected.find(o), gathered.find(o)};
        ASSERT_TRUE(b[0] && b[1]) << o;
        // random points in every cell of the leaf, its faces (lx, ly or lz = 7) included
        for (int n = 0; n < 64; ++n) {
            const Coord c = o.offsetBy(n & 7, (n * 3 + 1) & 7, (n * 5 + 2) & 7);
            const float x = float(c[0]) + u(rng), y = float(c[1]) + u(rng), z = float(c[2]) + u(rng);
            const Coord cell = render::cellOf(x, y, z);
            for (const float* brick : b) {
                float v = NAN;
                if (!render::DensityBricks::sample(brick, o, cell, x, y, z, v)) {
                    EXPECT_NE(cell & ~7, o) << "a cell in the leaf is always in its brick";
                    continue;
                }
                ASSERT_EQ(v, tree(x, y, z)) << cell;
                ++samples;
            }
        }
    }
    EXPECT_GT(samples, collected.count() * 100);
    // a LeafMap numbers every leaf as the bricks do, and a walk through it reports the brick of the
    // leaf each sample lies in
    const render::LeafMap map(occ->tree(), collected);
    ASSERT_FALSE(map.empty());
    for (auto it = occ->tree().cbeginLeaf(); it; ++it) {
        const int32_t i = map.slot(it->origin().offsetBy(3, 5, 7));
        ASSERT_EQ(i, collected.number(it->origin()));
        for (int w = 0; w < 8; ++w) // the walk reads the leaf's mask from the map's copy
            ASSERT_EQ(map.words(i)[w], it->getValueMask().getWord<uint64_t>(openvdb::Index(w))) << it->origin();
    }
    EXPECT_EQ(map.slot(Coord(8000, 0, 0)), -1);
    {
        render::LatticeWalk walk(occ->tree(), &collected, &map);
        std::mt19937 rr(9);
        std::uniform_real_distribution<double> uu(-1.0, 1.0);
        size_t checked = 0;
        for (int r = 0; r < 200; ++r) {
            Vec3d dir(uu(rr), uu(rr), uu(rr));
            if (dir.length() < 1e-3) continue;
            dir.normalize();
            const render::RayLattice lat(Vec3d(20.0) - 60.0 * dir, dir, 0.4, 0);
            walk.begin(lat, 0, 400);
            bool ok = true;
            walk.visit([&](int64_t, const render::LatticePoint& p, int offset) {
                ok = ok && walk.brickNumber() == collected.number(walk.leafOrigin()) &&
                     walk.leafOrigin() == (p.cell & ~7) && walk.brick() == collected.find(walk.leafOrigin()) &&
                     offset == render::DensityBricks::offset(walk.leafOrigin(), p.cell);
                ++checked;
                return false;
            });
            ASSERT_TRUE(ok) << "ray " << r;
        }
        EXPECT_GT(checked, 100u);
    }
    // without bricks, a walk given the density gathers each leaf's block as it enters it: the
    // bricks' very values, through the tree or a LeafMap, after many more leaves than its cache
    // has slots (the active 128^3 tile alone holds 4096 leaves), and no brick number
    {
        const render::LeafMap bare(occ->tree(), render::DensityBricks());
        ASSERT_FALSE(bare.empty());
        for (const render::LeafMap* m : {static_cast<const render::LeafMap*>(nullptr), &bare}) {
            render::LatticeWalk walk(occ->tree(), nullptr, m, &d->tree());
            std::mt19937 rr(17);
            std::uniform_real_distribution<double> uu(-1.0, 1.0);
            std::set<std::tuple<int, int, int>> leaves;
            size_t checked = 0;
            bool ok = true;
            for (int r = 0; r < 300; ++r) {
                Vec3d dir(uu(rr), uu(rr), uu(rr));
                if (dir.length() < 1e-3) continue;
                dir.normalize();
                const Vec3d centre = r % 2 ? Vec3d(0.0) : Vec3d(190.0, 60.0, 60.0);
                const render::RayLattice lat(centre - 150.0 * dir, dir, 0.4, 0);
                walk.begin(lat, 0, 750);
                walk.visit([&](int64_t, const render::LatticePoint& p, int offset) {
                    const Coord o = walk.leafOrigin();
                    const float* want = collected.find(o);
                    ok = ok && walk.brickNumber() == -1 && walk.brick() && want && o == (p.cell & ~7) &&
                         std::equal(want, want + render::DensityBricks::kSize, walk.brick()) &&
                         offset == render::DensityBricks::offset(o, p.cell);
                    leaves.insert({o[0], o[1], o[2]});
                    ++checked;
                    return !ok;
                });
                ASSERT_TRUE(ok) << "ray " << r << (m ? " (map)" : " (tree)");
            }
            EXPECT_GT(checked, 2000u);
            EXPECT_GT(leaves.size(), 300u) << "more leaves than the cache's 256 slots";
        }
    }
    // a cell outside the leaf is refused, not read past the block
    float v = 0.0f;
    const Coord o = occ->tree().cbeginLeaf()->origin();
    EXPECT_FALSE(render::DensityBricks::sample(collected.find(o), o, o.offsetBy(8, 0, 0), 0, 0, 0, v));
    EXPECT_FALSE(render::DensityBricks::sample(collected.find(o), o, o.offsetBy(0, -1, 0), 0, 0, 0, v));
    EXPECT_EQ(collected.find(Coord(8000, 0, 0)), nullptr);
    // over the byte limit no bricks are built: the marcher reads the tree
    render::DensityBricks::Collector small(render::DensityBricks::kSize * sizeof(float) * 10);
    render::buildOccupancy(*d, table, small.sink());
    EXPECT_TRUE(small.finish().empty());
    EXPECT_TRUE(render::DensityBricks(*d, occ->tree(), 1000).empty());
}

TEST(NormalPack, BrickIndicesReadTheSameRecordsAsTheTree)
{
    // a density and levels on the same voxels; the pack read with and without the brick hint
    const auto d = randomDensity(31);
    std::vector<Vec3SGrid::Ptr> levels;
    std::mt19937 rng(32);
    std::uniform_real_distribution<float> v(-1.0f, 1.0f);
    for (int l = 0; l < 3; ++l) {
        auto g = Vec3SGrid::create(Vec3s(0.0f));
        g->tree().topologyUnion(d->tree());
        g->tree().voxelizeActiveTiles();
        for (auto it = g->tree().beginValueOn(); it; ++it) it.setValue(Vec3s(v(rng), v(rng), v(rng)));
        levels.push_back(g);
    }
    render::DensityBricks::Collector blocks(size_t(1) << 30);
    const auto occ = render::buildOccupancy(*d, thresholdTable(0.3), blocks.sink());
    const render::DensityBricks bricks = blocks.finish();
    auto pack = render::buildNormalPack(*levels[0], levels, 3);
    render::attachBricks(pack, bricks);
    ASSERT_EQ(pack.bricks, bricks.count());
    render::PackedTrilinear hinted(pack), plain(pack);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    size_t compared = 0;
    for (int32_t b = 0; b < int32_t(bricks.count()); ++b) {
        const Coord o = bricks.origin(b);
        for (int n = 0; n < 32; ++n) {
            const float x = float(o[0]) + 8.0f * u(rng), y = float(o[1]) + 8.0f * u(rng), z = float(o[2]) + 8.0f * u(rng);
            Vec3s a[3], c[3];
            hinted.levels<3>(x, y, z, a, b, o);
            plain.levels<3>(x, y, z, c);
            for (int l = 0; l < 3; ++l) ASSERT_EQ(a[l], c[l]) << "brick " << b << " level " << l;
            ++compared;
        }
    }
    EXPECT_GT(compared, 1000u);
    // a sample whose cell lies outside the hinted brick's leaf reads the tree
    Vec3s a[3], c[3];
    const Coord o = bricks.origin(0);
    hinted.levels<3>(float(o[0]) + 20.5f, float(o[1]) + 0.5f, float(o[2]) + 0.5f, a, 0, o);
    plain.levels<3>(float(o[0]) + 20.5f, float(o[1]) + 0.5f, float(o[2]) + 0.5f, c);
    for (int l = 0; l < 3; ++l) EXPECT_EQ(a[l], c[l]) << "a cell outside the hinted leaf reads the tree";
}

