// exshade tests: the normal cascade over bricks (stack/cascade.h). Bricks that partition the
// index space, each computed from the whole density and normal set, merge into the whole
// cascade bit for bit: every leaf, its value mask and all 512 values (active and inactive), for
// the gradient and every level; for noisy volumes, both smoothing filters, the joint bilateral,
// sparse and dense taps, every estimator radius and anisotropic voxels. A brick computed from
// inputs cut to its box grown by cascadeReach is the same again (the reach is enough), and cut
// one voxel short it is not everywhere (the test can fail). A whole prep in bricks, its
// classification too made per brick from the source within the brick's reach, makes the whole
// prep's stack bit for bit. gaussian-direct has no reach.
#include "common/error.h"
#include "grids/scenes.h"
#include "stack/cascade.h"
#include "stack/prepare.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <cstring>

using namespace exshade;
using openvdb::Coord;
using openvdb::CoordBBox;
using openvdb::Vec3SGrid;

namespace {

template<typename GridT>
std::string difference(const GridT& a, const GridT& b)
{
    return tst::gridDifference(a, b);
}

/// Whether two masks have the same active voxels (their node layout may differ).
bool sameActiveVoxels(const openvdb::MaskGrid& a, const openvdb::MaskGrid& b)
{
    if (a.activeVoxelCount() != b.activeVoxelCount()) return false;
    auto onlyA = a.deepCopy();
    onlyA->tree().topologyDifference(b.tree());
    return onlyA->activeVoxelCount() == 0;
}

struct Case {
    std::string name;
    io::Volume volume;
    stack::PrepOptions options;
};

Case makeCase(const std::string& name, const grids::Scene& scene, int n, double noise)
{
    Case c{name, grids::sample(scene, {n, n, n}, noise, 3), {}};
    c.options.smooth.levels = 4;
    c.options.keepGradient = true;
    c.options.fullResolution = true;
    return c;
}

std::vector<Case> cases()
{
    std::vector<Case> out;
    out.push_back(makeCase("sphere, bilateral", grids::sphere(0.6, 0.3), 40, 0.05));
    {
        auto c = makeCase("torus, joint bilateral, cd4, anisotropic", grids::torus(), 40, 0.08);
        openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
        m.preScale(openvdb::Vec3d(0.6, 0.75, 1.3));
        c.volume.density->setTransform(openvdb::math::Transform::createLinearTransform(m));
        c.options.estimator = gradient::Estimator::CD4;
        c.options.smooth.densitySigma = 0.1;
        out.push_back(std::move(c));
    }
    {
        auto c = makeCase("marschner-lobb, gaussian, sparse taps, lr4d", grids::marschnerLobb(), 56, 0.02);
        c.options.smooth.filter = stack::Filter::Gaussian;
        c.options.smooth.denseTaps = false;
        c.options.estimator = gradient::Estimator::LR4D;
        c.options.smooth.scale = 1.2 * c.volume.density->voxelSize()[0]; // steps of 1.2, 2.4 and 4.8 voxels
        out.push_back(std::move(c));
    }
    return out;
}

/// The bricks of `size`, each from the whole inputs, merged.
stack::Cascade bricked(const stack::CascadeInput& in, int size)
{
    stack::Cascade whole;
    for (const auto& box : stack::brickBoxes(in.normals->evalActiveVoxelBoundingBox(), size))
        stack::mergeBrick(whole, stack::cascade(in, box));
    return whole;
}

void expectSame(const stack::Cascade& a, const stack::Cascade& b, const std::string& what)
{
    ASSERT_TRUE(a.gradient && b.gradient) << what;
    EXPECT_EQ(difference(*a.gradient, *b.gradient), "") << what << ": gradient";
    ASSERT_EQ(a.levels.size(), b.levels.size()) << what;
    for (size_t i = 0; i < a.levels.size(); ++i) EXPECT_EQ(difference(*a.levels[i], *b.levels[i]), "") << what << ": level " << i;
}

} // namespace

TEST(Cascade, BricksMergeIntoTheWholeCascadeBitForBit)
{
    for (auto& c : cases()) {
        const auto r = stack::prepare(c.volume, c.options);
        const auto in = stack::cascadeInput(r.classification, c.volume.dataBox, c.options);
        const auto whole = stack::cascade(in);
        // the smoothing scale's box: N's, as V's grown by a voxel and clipped to the data box
        CoordBBox nbox = r.classification.visibleBox;
        nbox.expand(1);
        if (c.volume.dataBox) nbox.intersect(*c.volume.dataBox);
        EXPECT_EQ(r.classification.normals->evalActiveVoxelBoundingBox(), nbox) << c.name;
        const auto reach = stack::cascadeReach(in, c.volume.density->voxelSize());
        ASSERT_TRUE(reach) << c.name;
        EXPECT_GE(reach->x(), 5) << c.name << ": the reach covers the smoothing steps";
        for (const int size : {8, 16, 24}) expectSame(whole, bricked(in, size), c.name + ", bricks of " + std::to_string(size));
    }
}

TEST(Cascade, ABrickNeedsItsInputsOnlyWithinItsReach)
{
    for (auto& c : cases()) {
        const auto r = stack::prepare(c.volume, c.options);
        const auto in = stack::cascadeInput(r.classification, c.volume.dataBox, c.options);
        const auto whole = stack::cascade(in);
        const Coord reach = *stack::cascadeReach(in, c.volume.density->voxelSize());
        // a brick in the middle of the volume, whose margin holds surface
        const CoordBBox all = in.normals->evalActiveVoxelBoundingBox();
        const Coord mid((all.min().x() + all.max().x()) / 2, (all.min().y() + all.max().y()) / 2,
                        (all.min().z() + all.max().z()) / 2);
        const Coord lo(mid.x() & ~7, mid.y() & ~7, mid.z() & ~7);
        const CoordBBox owned(lo - Coord(8), lo + Coord(7));
        const auto cut = [&](const Coord& margin) {
            const CoordBBox keep(owned.min() - margin, owned.max() + margin);
            auto density = in.density->deepCopy();
            density->tree().clip(keep);
            auto normals = in.normals->deepCopy();
            normals->tree().clip(keep);
            stack::CascadeInput part = in;
            part.density = density.get();
            part.normals = normals.get();
            return stack::cascade(part, owned);
        };
        // the whole cascade's voxels in `owned`
        stack::Cascade expected;
        expected.gradient = whole.gradient->deepCopy();
        expected.gradient->tree().clip(owned);
        for (const auto& l : whole.levels) {
            expected.levels.push_back(l->deepCopy());
            expected.levels.back()->tree().clip(owned);
        }
        ASSERT_GT(expected.levels.back()->activeVoxelCount(), 50u) << c.name << ": the brick holds surface";
        expectSame(expected, cut(reach), c.name + ", inputs cut at the reach");
        // one voxel short on every axis, the last level changes somewhere: the reach is tight
        // enough to matter (this test can fail)
        const auto shortCut = cut(reach - Coord(1));
        EXPECT_NE(difference(*expected.levels.back(), *shortCut.levels.back()), "") << c.name;
    }
}

TEST(Cascade, APrepInBricksMakesTheWholePrepsStackBitForBit)
{
    auto all = cases();
    all[0].options.fullResolution = false; // coarsened levels too, on the merged ones
    all[0].options.keepGradient = false;
    for (auto& c : all) {
        const auto a = stack::prepare(c.volume, c.options);
        for (const int size : {16, 32}) {
            const auto b = stack::prepareInBricks(c.volume, c.options, size);
            const std::string what = c.name + ", bricks of " + std::to_string(size);
            EXPECT_EQ(difference(*a.stack.density, *b.stack.density), "") << what << ": density";
            ASSERT_EQ(bool(a.stack.gradient), bool(b.stack.gradient)) << what;
            if (a.stack.gradient) {
                EXPECT_EQ(difference(*a.stack.gradient, *b.stack.gradient), "") << what << ": gradient";
            }
            ASSERT_EQ(a.stack.levels.size(), b.stack.levels.size()) << what;
            for (size_t i = 0; i < a.stack.levels.size(); ++i)
                EXPECT_EQ(difference(*a.stack.levels[i], *b.stack.levels[i]), "") << what << ": level " << i;
            EXPECT_EQ(a.stack.info.half, b.stack.info.half) << what;
            EXPECT_EQ(a.stack.info.scale, b.stack.info.scale) << what;
            EXPECT_EQ(a.stack.info.levelSigmas, b.stack.info.levelSigmas) << what;
            // the merged parts of V and N are the whole ones
            EXPECT_TRUE(sameActiveVoxels(*a.classification.visible, *b.classification.visible)) << what;
            EXPECT_TRUE(sameActiveVoxels(*a.classification.normals, *b.classification.normals)) << what;
        }
    }
}

TEST(Cascade, GaussianDirectHasNoReachAndRunsOnlyWhole)
{
    auto c = makeCase("sphere", grids::sphere(0.6, 0.3), 24, 0.0);
    c.options.smooth.filter = stack::Filter::GaussianDirect;
    const auto r = stack::prepare(c.volume, c.options);
    const auto in = stack::cascadeInput(r.classification, c.volume.dataBox, c.options);
    EXPECT_FALSE(stack::cascadeReach(in, c.volume.density->voxelSize()));
    EXPECT_THROW(stack::cascade(in, CoordBBox(Coord(0), Coord(15))), Error);
    EXPECT_EQ(stack::cascade(in).levels.size(), 4u);
    EXPECT_THROW(stack::prepareInBricks(c.volume, c.options, 16), UsageError);
    c.options.smooth.filter = stack::Filter::Bilateral;
    EXPECT_THROW(stack::prepareInBricks(c.volume, c.options, 12), UsageError);
}

TEST(Cascade, BrickBoxesPartitionTheirBounds)
{
    const CoordBBox bounds(Coord(-19, 3, -8), Coord(21, 40, 7));
    for (const int size : {8, 16, 24}) {
        const auto boxes = stack::brickBoxes(bounds, size);
        uint64_t covered = 0;
        for (size_t i = 0; i < boxes.size(); ++i) {
            EXPECT_EQ(boxes[i].dim(), Coord(size)) << size;
            for (int a = 0; a < 3; ++a) EXPECT_EQ(((boxes[i].min()[a] % size) + size) % size, 0) << size;
            for (size_t j = 0; j < i; ++j) EXPECT_FALSE(boxes[i].hasOverlap(boxes[j])) << size;
            CoordBBox part = boxes[i];
            part.intersect(bounds);
            covered += part.empty() ? 0 : part.volume();
        }
        EXPECT_EQ(covered, bounds.volume()) << size;
    }
    EXPECT_THROW(stack::brickBoxes(bounds, 12), Error);
}
