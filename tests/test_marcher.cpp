// The marcher's concepts, each against a brute-force reference on synthetic data: the lattice
// (render/march/lattice.h), the ray span, the lattice walk over an occupancy tree
// (render/march/walk.h) and the leaf map (render/scene/leaf_map.h).
#include "render/scene/density_bricks.h"
#include "render/integrate/march_models.h"
#include "render/march/lattice.h"
#include "render/scene/leaf_map.h"
#include "render/scene/normal_pack.h"
#include "render/scene/occupancy.h"
#include "render/scene/transfer_function.h"
#include "render/march/sampler.h"
#include "render/march/walk.h"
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

/// A mask of scattered clusters (some leaves dense, some nodes empty at every level) in a
/// 300^3 region around the origin, with one cluster far out to force a 4096^3 jump.
MaskTree::Ptr clusteredMask(uint32_t seed)
{
    auto t = std::make_shared<MaskTree>(false);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> centre(-150, 150), offset(-6, 6), coin(0, 3);
    for (int c = 0; c < 25; ++c) {
        const Coord o(centre(rng), centre(rng), centre(rng));
        for (int n = 0; n < 400; ++n) t->setValueOn(o.offsetBy(offset(rng), offset(rng), offset(rng)));
    }
    for (int n = 0; n < 200; ++n) t->setValueOn(Coord(5000 + offset(rng), offset(rng), offset(rng)));
    return t;
}

/// Every k in [k0, k1] whose lattice point's cell is active: what the walk must return. Each
/// point is computed on its own (at(k)), not stepped to.
std::vector<int64_t> bruteForce(const MaskTree& t, const render::RayLattice& lat, int64_t k0, int64_t k1)
{
    std::vector<int64_t> ks;
    for (int64_t k = k0; k <= k1; ++k) {
        render::RayLattice::Fixed P[3];
        lat.at(k, P);
        if (t.isValueOn(render::RayLattice::point(P).cell)) ks.push_back(k);
    }
    return ks;
}

} // namespace

TEST(RayLattice, SteppingAndJumpingReachTheSamePointsNearTheExactOnes)
{
    std::mt19937 rng(12);
    std::uniform_real_distribution<double> u(-1.0, 1.0), pos(-3000.0, 3000.0), step(0.01, 3.0);
    std::uniform_int_distribution<int64_t> anchor(-1000, 1000);
    for (int r = 0; r < 300; ++r) {
        Vec3d o(pos(rng), pos(rng), pos(rng)), d(u(rng), u(rng), u(rng));
        if (r % 5 == 0) d = Vec3d(0.0, -1.0, 0.0); // zero components, a negative one
        if (d.length() < 1e-3) continue;
        d.normalize();
        const double dt = step(rng);
        const int64_t ka = anchor(rng);
        const render::RayLattice lat(o, d, dt, ka);
        render::RayLattice::Fixed P[3];
        lat.at(ka, P);
        for (int64_t k = ka; k < ka + 5000; ++k, lat.step(P)) {
            render::RayLattice::Fixed Q[3];
            lat.at(k, Q);
            ASSERT_TRUE(P[0] == Q[0] && P[1] == Q[1] && P[2] == Q[2]) << "stepping drifted from at(k) at k " << k;
            if (k % 97 != 0) continue;
            const render::LatticePoint p = render::RayLattice::point(P);
            const Vec3d exact = o + (double(k) * dt) * d;
            // the documented bound: half a unit of the last place for the anchor, half for each
            // step (1e-9 covers the double arithmetic of the anchor and of `exact`)
            const double bound = (double(k - ka) + 1.0) * 0.5 / render::RayLattice::kOne + 1e-9;
            for (int a = 0; a < 3; ++a) {
                const double got = double(p.cell[a]) + double(a == 0 ? p.u : a == 1 ? p.v : p.w);
                ASSERT_LE(std::fabs(got - exact[a]), bound) << "axis " << a << " k " << k;
            }
        }
    }
}

TEST(RaySpan, SkippingKeepsEveryLatticePointInTheMarchBox)
{
    // the skipping span must hold every k of the unskipped span whose lattice point lies in the
    // march box, faces included: half the rays put a lattice point on a face of it in double
    std::mt19937 rng(31);
    std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0), step(0.01, 2.0);
    std::uniform_int_distribution<int> corner(-60, 0), side(1, 120), kstar(0, 3000);
    size_t checked = 0, onFace = 0, parallelChecked = 0;
    for (int r = 0; r < 3000; ++r) {
        Vec3d ilo, ihi, mlo, mhi;
        for (int a = 0; a < 3; ++a) {
            ilo[a] = corner(rng);
            ihi[a] = ilo[a] + side(rng);
            mlo[a] = std::floor(ilo[a] + unit(rng) * (ihi[a] - ilo[a]));
            mhi[a] = std::min(ihi[a], mlo[a] + 1.0 + std::floor(unit(rng) * (ihi[a] - mlo[a])));
        }
        const BBoxd index(ilo, ihi), march(mlo, mhi);
        Vec3d d(u(rng), u(rng), u(rng));
        // axis-parallel rays (common: axis-aligned views): one or two zero components, so the
        // slab tests take their parallel branch, with the origin on a face when aimed at one
        if (r % 5 == 1) d[r / 5 % 3] = 0.0;
        if (r % 5 == 3) d[r / 5 % 3] = d[(r / 5 + 1) % 3] = 0.0;
        if (d.length() < 1e-3) continue;
        d.normalize();
        const double dt = step(rng);
        Vec3d o(u(rng) * 300.0, u(rng) * 300.0, u(rng) * 300.0);
        if (r % 2 == 0) { // lattice point k* on a face of the march box
            Vec3d q(mlo[0] + unit(rng) * (mhi[0] - mlo[0]), mlo[1] + unit(rng) * (mhi[1] - mlo[1]),
                    mlo[2] + unit(rng) * (mhi[2] - mlo[2]));
            const int a = r / 2 % 3;
            q[a] = r % 4 == 0 ? mlo[a] : mhi[a];
            o = q - (double(kstar(rng)) * dt) * d;
        }
        int64_t ka = 0, kb = 0, k0 = 0, k1 = 0, ka2 = 0;
        if (!render::detail::raySpan(o, d, dt, index, nullptr, ka, k0, kb)) continue;
        ASSERT_EQ(k0, ka);
        const bool any = render::detail::raySpan(o, d, dt, index, &march, ka2, k0, k1);
        if (any) {
            ASSERT_EQ(ka2, ka) << "the anchor does not depend on skipping";
        }
        const render::RayLattice lat(o, d, dt, ka);
        for (int64_t k = ka; k <= kb; ++k) {
            const Vec3d p = lat.indexPoint(k);
            bool in = true, face = false;
            for (int a = 0; a < 3; ++a) {
                in = in && p[a] >= mlo[a] && p[a] <= mhi[a];
                face = face || std::fabs(p[a] - mlo[a]) < 1e-3 || std::fabs(p[a] - mhi[a]) < 1e-3;
            }
            if (!in) continue;
            ++checked;
            onFace += face;
            parallelChecked += d[0] == 0.0 || d[1] == 0.0 || d[2] == 0.0;
            ASSERT_TRUE(any && k >= k0 && k <= k1) << "ray " << r << " k " << k << " in the march box, span [" << k0
                                                   << ", " << k1 << "]";
        }
    }
    EXPECT_GT(checked, 10000u);
    EXPECT_GT(onFace, 100u) << "the rays aimed at faces reach them";
    EXPECT_GT(parallelChecked, 1000u) << "axis-parallel rays reach the march box";
}

TEST(LatticeWalk, VisitsExactlyTheSamplesInActiveCellsOnRandomRays)
{
    // through the tree, and through a LeafMap of it (whose coarse blocks jump 32^3 at a time)
    for (uint32_t seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
        const bool withMap = seed > 3;
        const auto mask = clusteredMask(seed);
        const render::LeafMap map = withMap ? render::LeafMap(*mask, render::DensityBricks()) : render::LeafMap();
        ASSERT_EQ(map.empty(), !withMap) << "the clustered mask's leaf box fits the map";
        render::LatticeWalk walk(*mask, nullptr, &map);
        std::mt19937 rng(seed * 77);
        std::uniform_real_distribution<double> u(-1.0, 1.0), pos(-200.0, 200.0), step(0.05, 2.0);
        uint64_t samples = 0, visited = 0, probes = 0;
        for (int r = 0; r < 400; ++r) {
            Vec3d o(pos(rng), pos(rng), pos(rng)), d(u(rng), u(rng), u(rng));
            if (r % 7 == 0) d = Vec3d(1.0, 0.0, 0.0); // axis-aligned rays: zero components
            if (r % 11 == 0) { o = Vec3d(-100.0, pos(rng), pos(rng)); d = Vec3d(1.0, 0.0, 0.0); } // through the far cluster's row
            if (d.length() < 1e-3) continue;
            d.normalize();
            const double dt = step(rng);
            const int64_t k0 = 0, k1 = int64_t(6000.0 / dt);
            const render::RayLattice lat(o, d, dt, k0);
            const auto want = bruteForce(*mask, lat, k0, k1);
            std::vector<int64_t> got;
            // in one span, and in two that meet just past a visited sample: the second begins
            // (most often) in the leaf the first left current, which the walk keeps from one
            // begin() to the next, at a point other than the one after its last sample; and in
            // one whose visit stops at a sample (an early termination), then a span after it
            bool pointsOk = true;
            const auto walkSpan = [&](int64_t a, int64_t b, int64_t stopAt = INT64_MAX) {
                walk.begin(lat, a, b);
                walk.visit([&](int64_t k, const render::LatticePoint& p, int offset) {
                    got.push_back(k);
                    render::RayLattice::Fixed P[3];
                    lat.at(k, P);
                    const render::LatticePoint q = render::RayLattice::point(P);
                    // the point visited is the lattice point itself, and the offset its cell's
                    // in the leaf's 9^3 block
                    pointsOk = pointsOk && p.cell == q.cell && p.u == q.u && p.v == q.v && p.w == q.w &&
                               offset == render::DensityBricks::offset(p.cell & ~7, p.cell);
                    return k >= stopAt;
                });
            };
            walkSpan(k0, k1);
            ASSERT_TRUE(pointsOk) << "seed " << seed << " ray " << r;
            ASSERT_EQ(got, want) << "seed " << seed << " ray " << r << " dt " << dt << (withMap ? " (map)" : "");
            if (!want.empty()) {
                const int64_t m = std::min(k1 - 1, want[want.size() / 2] + 1);
                got.clear();
                walkSpan(k0, m);
                walkSpan(m + 1, k1);
                ASSERT_EQ(got, want) << "two spans, split after " << m << ": seed " << seed << " ray " << r;
                const int64_t stop = want[want.size() / 2];
                got.clear();
                walkSpan(k0, k1, stop); // stops at the middle sample: the rest of the span is not visited
                ASSERT_EQ(got, std::vector<int64_t>(want.begin(), want.begin() + std::ptrdiff_t(want.size() / 2 + 1)));
                walkSpan(stop + 1, k1);
                ASSERT_EQ(got, want) << "a stopped span, then the rest: seed " << seed << " ray " << r;
                ASSERT_TRUE(pointsOk);
            }
            samples += uint64_t(k1 - k0 + 1);
            visited += got.size();
        }
        probes = walk.jumps();
        EXPECT_GT(visited, 0u);
        // the walk crosses empty nodes in jumps: far fewer jumps than lattice points
        EXPECT_LT(probes * 20, samples) << "jumps " << probes << " of " << samples << " samples";
    }
}

namespace {

/// The slots (origin >> 3) of a mask's leaves, and their box.
std::vector<Coord> leafSlots(const MaskTree& mask, CoordBBox& box)
{
    std::vector<Coord> slots;
    for (auto it = mask.cbeginLeaf(); it; ++it) {
        slots.push_back(it->origin() >> 3);
        box.expand(slots.back());
    }
    return slots;
}

} // namespace

TEST(LeafMap, TheCubeAheadOfASlotIsEmptyAndAsLargeAsItCanDouble)
{
    // against a brute-force search over the leaves, on the clustered masks: forwardCube's cube
    // holds its slot in the corner facing away from the direction and no leaf; below the cap, the
    // cube of twice its side, placed the same way, holds one
    for (uint32_t seed : {7u, 8u}) {
        const auto mask = clusteredMask(seed);
        const render::LeafMap map(*mask, render::DensityBricks());
        ASSERT_FALSE(map.empty());
        CoordBBox box; // the leaves' slots' box: the map's
        const std::vector<Coord> leaves = leafSlots(*mask, box);
        auto anyIn = [&](const Coord& lo, int n) {
            for (const Coord& q : leaves)
                if (q[0] >= lo[0] && q[0] < lo[0] + n && q[1] >= lo[1] && q[1] < lo[1] + n && q[2] >= lo[2] && q[2] < lo[2] + n)
                    return true;
            return false;
        };
        std::mt19937 rng(seed * 3);
        std::uniform_int_distribution<int> pos(-200, 200), coin(0, 1);
        int large = 0, capped = 0;
        for (int t = 0; t < 3000; ++t) {
            const Coord ijk(pos(rng), pos(rng), pos(rng));
            const bool forward[3] = {coin(rng) == 1, coin(rng) == 1, coin(rng) == 1};
            Coord lo;
            const int n = map.forwardCube(ijk, forward, lo);
            if (!box.isInside(ijk >> 3)) {
                ASSERT_EQ(n, 0) << "outside the map's box";
                continue;
            }
            if (map.slot(ijk) >= 0) continue;
            ASSERT_GE(n, 1);
            const Coord s = ijk >> 3;
            for (int a = 0; a < 3; ++a) ASSERT_EQ(lo[a], forward[a] ? s[a] : s[a] - n + 1) << "the slot's corner";
            ASSERT_FALSE(anyIn(lo, n)) << "a leaf in the cube of side " << n << " ahead of " << ijk;
            if (n < render::LeafMap::kMaxForward) {
                Coord lo2;
                for (int a = 0; a < 3; ++a) lo2[a] = forward[a] ? s[a] : s[a] - 2 * n + 1;
                ASSERT_TRUE(anyIn(lo2, 2 * n)) << "the cube ahead of " << ijk << " could be twice as large";
            }
            large += n >= 4;
            capped += n == render::LeafMap::kMaxForward;
        }
        EXPECT_GT(large, 100) << "the masks have empty space around their clusters";
        EXPECT_GT(capped, 0);
    }
}

TEST(LeafMap, AnEmptySlotsRadiusIsTheLargestEmptyCubeAroundIt)
{
    // against a brute-force search over the leaves, on the clustered masks: the cube of radius r
    // holds no leaf, and (below the cap) the cube of radius r + 1 holds one
    for (uint32_t seed : {7u, 8u}) {
        const auto mask = clusteredMask(seed);
        const render::LeafMap map(*mask, render::DensityBricks());
        ASSERT_FALSE(map.empty());
        CoordBBox box; // the leaves' slots' box: the map's
        const std::vector<Coord> leaves = leafSlots(*mask, box);
        auto chebyshev = [&](const Coord& L) {
            int best = std::numeric_limits<int>::max();
            for (const Coord& q : leaves)
                best = std::min(best, std::max({std::abs(q[0] - L[0]), std::abs(q[1] - L[1]), std::abs(q[2] - L[2])}));
            return best;
        };
        std::mt19937 rng(seed);
        std::uniform_int_distribution<int> pos(-200, 200);
        int withRadius = 0, capped = 0;
        for (int n = 0; n < 3000; ++n) {
            const Coord ijk(pos(rng), pos(rng), pos(rng));
            if (map.slot(ijk) >= 0) {
                ASSERT_EQ(map.emptyRadius(ijk), 0);
                continue;
            }
            const int r = map.emptyRadius(ijk), d = chebyshev(ijk >> 3);
            ASSERT_LT(r, d) << "a leaf inside the cube of radius " << r << " around " << ijk;
            if (!box.isInside(ijk >> 3)) {
                ASSERT_EQ(r, 0) << "outside the map's box";
                continue;
            }
            if (r < render::LeafMap::kMaxRadius) {
                ASSERT_EQ(r, d - 1) << "the cube around " << ijk << " could be larger";
            }
            withRadius += r > 0;
            capped += r == render::LeafMap::kMaxRadius;
        }
        EXPECT_GT(withRadius, 100) << "the masks have empty space around their clusters";
        EXPECT_GT(capped, 0);
    }
}

TEST(Termination, TheFloatStopIsTheDoubleTestForEveryFloatAroundIt)
{
    // the marcher compares its float opacity with stopOpacity(t) instead of with t in double
    for (double t : {0.998, 1.0 - 255.0 / 32767.0, 0.9, 0.75, 0.5000001, 1.0, 0.99999999}) {
        const float s = render::detail::stopOpacity(t);
        EXPECT_GE(double(s), t);
        EXPECT_LT(double(std::nextafter(s, 0.0f)), t) << "the smallest such float";
        float a = s;
        for (int i = 0; i < 40; ++i) a = std::nextafter(a, 0.0f);
        for (int i = 0; i < 80; ++i, a = std::nextafter(a, 2.0f))
            ASSERT_EQ(a >= s, double(a) >= t) << "t " << t << " a " << a;
    }
}

TEST(LatticeWalk, AnEmptyTreeYieldsNothingAndAFullLeafEverySample)
{
    MaskTree empty(false);
    render::LatticeWalk w0(empty);
    const render::RayLattice l0(Vec3d(-50, 0.5, 0.5), Vec3d(1, 0, 0), 0.5, 0);
    w0.begin(l0, 0, 200);
    int visited = 0;
    w0.visit([&](int64_t, const render::LatticePoint&, int) { return ++visited, false; });
    EXPECT_EQ(visited, 0);

    MaskTree full(false);
    full.sparseFill(CoordBBox(Coord(0), Coord(7)), true, true);
    full.voxelizeActiveTiles();
    render::LatticeWalk w1(full);
    const render::RayLattice l1(Vec3d(-10.25, 3.5, 3.5), Vec3d(1, 0, 0), 0.5, 0);
    w1.begin(l1, 0, 100);
    std::vector<int64_t> got;
    w1.visit([&](int64_t k, const render::LatticePoint&, int) { return got.push_back(k), false; });
    // x in [0, 8): t in [10.25, 18.25): k = 21 .. 36
    ASSERT_EQ(got.size(), 16u);
    EXPECT_EQ(got.front(), 21);
    EXPECT_EQ(got.back(), 36);
}

