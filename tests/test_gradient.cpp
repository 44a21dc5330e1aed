// Gradient estimators against analytic gradients, on anisotropic grids and at the data border.
#include "classify/classify.h"
#include "gradient/gradient.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <openvdb/tools/Interpolation.h>

using namespace exshade;
using openvdb::Vec3d;

namespace {

openvdb::Vec3SGrid::Ptr gradientOf(const io::Volume& v, gradient::Estimator e, classify::Result* out = nullptr)
{
    classify::Options o;
    o.estimatorRadius = gradient::estimatorRadius(e);
    auto c = classify::classify(v, o);
    auto g = gradient::estimate(*c.density, *c.normals, v.dataBox, e);
    if (out) *out = c;
    return g;
}

struct Bound { gradient::Estimator e; double mean, p95; };

} // namespace

TEST(Stencil, EveryEstimatorIsExactOnALinearFieldWithAnisotropicSpacing)
{
    // f = 3x - 2y + 0.5z in world units, spacing 0.5 x 1 x 3
    const Vec3d h(0.5, 1.0, 3.0), a(3.0, -2.0, 0.5);
    for (auto e : gradient::allEstimators()) {
        Vec3d g(0.0);
        double sum = 0;
        for (const auto& t : gradient::stencil(e, h)) {
            const Vec3d x(t.offset[0] * h[0], t.offset[1] * h[1], t.offset[2] * h[2]);
            g += t.coef * (a.dot(x) + 7.0);
            sum += t.coef.length();
        }
        EXPECT_GT(sum, 0.0);
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(g[i], a[i], 1e-12) << gradient::estimatorName(e);
    }
}

TEST(Estimators, MatchTheAnalyticGradientOnMarschnerLobb81)
{
    // Measured at voxels with 0.3 <= rho <= 0.7, 3 voxels inside the box: cd 3.94/8.15,
    // cd4 1.13/2.86, lr4d 5.57/12.9, bspline 3.80/9.98 (mean/p95 degrees). Bounds 1.25x.
    const auto scene = grids::marschnerLobb();
    const auto vol = grids::sample(scene, {81, 81, 81});
    const Bound bounds[] = {{gradient::Estimator::CD, 4.9, 10.2},
                            {gradient::Estimator::CD4, 1.4, 3.6},
                            {gradient::Estimator::LR4D, 7.0, 16.2},
                            {gradient::Estimator::BSPLINE, 4.75, 12.5}};
    for (const auto& b : bounds) {
        const auto s = tst::voxelError(*gradientOf(vol, b.e), scene, 0.3, 0.7, 3 * vol.density->voxelSize()[0]);
        ASSERT_GT(s.count, 10000u);
        EXPECT_LT(s.mean, b.mean) << gradient::estimatorName(b.e);
        EXPECT_LT(s.p95, b.p95) << gradient::estimatorName(b.e);
        std::printf("ML81 %-8s mean %.3f p95 %.3f max %.3f (n=%zu)\n", gradient::estimatorName(b.e).c_str(),
                    s.mean, s.p95, s.max, s.count);
    }
}

TEST(Estimators, MatchTheAnalyticGradientOnASphere64)
{
    const auto scene = grids::sphere();
    const auto vol = grids::sample(scene, {64, 64, 64});
    // measured (mean/p95 degrees, 0.05 <= rho <= 0.95): cd 0.435/0.859, cd4 0.104/0.635,
    // lr4d 0.326/0.675, bspline 0.015/0.088
    const Bound bounds[] = {{gradient::Estimator::CD, 0.55, 1.1},
                            {gradient::Estimator::CD4, 0.15, 0.8},
                            {gradient::Estimator::LR4D, 0.42, 0.85},
                            {gradient::Estimator::BSPLINE, 0.03, 0.12}};
    for (const auto& b : bounds) {
        const auto s = tst::voxelError(*gradientOf(vol, b.e), scene, 0.05, 0.95);
        ASSERT_GT(s.count, 1000u);
        EXPECT_LT(s.mean, b.mean) << gradient::estimatorName(b.e);
        EXPECT_LT(s.p95, b.p95) << gradient::estimatorName(b.e);
        std::printf("sphere64 %-8s mean %.3f p95 %.3f max %.3f (n=%zu)\n", gradient::estimatorName(b.e).c_str(),
                    s.mean, s.p95, s.max, s.count);
    }
}

TEST(Estimators, AnisotropicSamplingGivesTheSameNormals)
{
    // The sphere sampled 1x1x1 (97^3) and 1x1x3 (97x97x33): at the voxels the two share (every
    // third z slice) the normals must agree within a bound, so the spacing is honoured.
    const auto scene = grids::sphere(0.6, 0.4);
    const auto iso = grids::sample(scene, {97, 97, 97});
    const auto aniso = grids::sample(scene, {97, 97, 33});
    ASSERT_NEAR(aniso.density->voxelSize()[2], 3.0 * iso.density->voxelSize()[2], 1e-12);
    for (auto e : gradient::allEstimators()) {
        auto gi = gradientOf(iso, e), ga = gradientOf(aniso, e);
        auto ai = gi->getConstAccessor();
        std::vector<double> errs, wrongScale;
        for (auto it = ga->cbeginValueOn(); it; ++it) {
            const openvdb::Coord c = it.getCoord();
            const Vec3d w = ga->indexToWorld(c);
            const double v = scene.value(w);
            if (v < 0.1 || v > 0.9) continue;
            const openvdb::Coord ci(c[0], c[1], c[2] * 3);
            if (!ai.isValueOn(ci)) continue;
            errs.push_back(tst::angleDeg(Vec3d(*it), Vec3d(ai.getValue(ci))));
            // what ignoring the spacing would give: the z component 3x too large
            Vec3d ignored(*it);
            ignored[2] *= 3.0;
            wrongScale.push_back(tst::angleDeg(ignored, Vec3d(ai.getValue(ci))));
        }
        const auto s = tst::stats(errs), w = tst::stats(wrongScale);
        ASSERT_GT(s.count, 500u);
        std::printf("aniso %-8s mean %.3f p95 %.3f (ignoring spacing: mean %.3f)\n",
                    gradient::estimatorName(e).c_str(), s.mean, s.p95, w.mean);
        EXPECT_LT(s.mean, 0.6) << gradient::estimatorName(e); // measured 0.01 (cd4) .. 0.34 (cd)
        EXPECT_LT(s.mean, 0.25 * w.mean) << gradient::estimatorName(e);
    }
}

TEST(Border, NoFalseGradientWhereTheSurfaceMeetsTheDataBox)
{
    // rho = 0.5 + 0.5 y is constant in x and z, and its surfaces run into the data box's x and z
    // faces. Outside the box there is no data; reading the background there would invent x/z
    // gradients at the faces. Every estimator must return (0, 0.5, 0) everywhere, faces included.
    const auto scene = grids::ramp();
    const auto vol = grids::sample(scene, {24, 24, 24});
    for (auto e : gradient::allEstimators()) {
        auto g = gradientOf(vol, e);
        size_t n = 0, faces = 0;
        for (auto it = g->cbeginValueOn(); it; ++it) {
            const Vec3d v(*it);
            const openvdb::Coord c = it.getCoord();
            const bool yEdge = c[1] < 2 || c[1] > 21; // along y the box edge does truncate the ramp
            if (yEdge) continue;
            ++n;
            if (c[0] == 0 || c[0] == 23 || c[2] == 0 || c[2] == 23) ++faces;
            ASSERT_NEAR(v[0], 0.0, 1e-5) << gradient::estimatorName(e) << " at " << c;
            ASSERT_NEAR(v[2], 0.0, 1e-5) << gradient::estimatorName(e) << " at " << c;
            ASSERT_NEAR(v[1], 0.5, 1e-4) << gradient::estimatorName(e) << " at " << c;
        }
        EXPECT_GT(faces, 100u);
        EXPECT_GT(n, 1000u);
    }
}

TEST(Border, ClassificationChangesNoGradient)
{
    // Gradients computed on the classified (sparse) density equal those computed on the whole
    // source at every voxel of the normal set: the stored set covers each stencil.
    const auto scene = grids::torus();
    const auto vol = grids::sample(scene, {64, 64, 64});
    for (auto e : gradient::allEstimators()) {
        classify::Result c;
        auto sparse = gradientOf(vol, e, &c);
        auto full = gradient::estimate(*vol.density, *c.normals, vol.dataBox, e);
        auto af = full->getConstAccessor();
        size_t n = 0;
        for (auto it = sparse->cbeginValueOn(); it; ++it, ++n)
            ASSERT_EQ(*it, af.getValue(it.getCoord())) << gradient::estimatorName(e) << " at " << it.getCoord();
        EXPECT_GT(n, 10000u);
        EXPECT_LT(c.density->activeVoxelCount(), vol.dataBox->volume() / 2);
    }
}

TEST(Normalize, ZeroGradientGivesTheZeroNormalNeverNaN)
{
    auto g = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    auto acc = g->getAccessor();
    acc.setValueOn(openvdb::Coord(0), openvdb::Vec3s(0.0f));
    acc.setValueOn(openvdb::Coord(1), openvdb::Vec3s(1e-12f, 0.0f, 0.0f));
    acc.setValueOn(openvdb::Coord(2), openvdb::Vec3s(0.0f, 3.0f, 4.0f));
    auto n = gradient::normalize(*g, 1e-9f);
    auto na = n->getConstAccessor();
    EXPECT_EQ(na.getValue(openvdb::Coord(0)), openvdb::Vec3s(0.0f));
    EXPECT_EQ(na.getValue(openvdb::Coord(1)), openvdb::Vec3s(0.0f));
    EXPECT_NEAR(na.getValue(openvdb::Coord(2))[1], 0.6f, 1e-6f);
    EXPECT_EQ(n->getVectorType(), openvdb::VEC_COVARIANT_NORMALIZE);
}
