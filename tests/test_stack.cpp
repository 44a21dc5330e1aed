// The multiscale normal stack: smoothing properties, degenerate geometry, and the stack file.
#include "classify/classify.h"
#include "common/error.h"
#include "gradient/gradient.h"
#include "io/vdb_write.h"
#include "stack/prepare.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <tbb/task_arena.h>
#include <algorithm>
#include <functional>
#include <cmath>

using namespace exshade;
using openvdb::Vec3d;
using openvdb::Vec3s;

namespace {

stack::PrepResult prep(const io::Volume& v, stack::Filter f, int levels = 4)
{
    stack::PrepOptions o;
    o.fullResolution = true; // the levels compared voxel by voxel; the compact layout has its own tests
    o.keepGradient = true;
    o.smooth.filter = f;
    o.smooth.levels = levels;
    return stack::prepare(v, o);
}

/// Every active normal is unit length or exactly zero, and finite.
void expectUnitOrZero(const openvdb::Vec3SGrid& g, size_t* zeros = nullptr)
{
    size_t z = 0;
    for (auto it = g.cbeginValueOn(); it; ++it) {
        const Vec3s n = *it;
        ASSERT_TRUE(std::isfinite(n[0]) && std::isfinite(n[1]) && std::isfinite(n[2])) << g.getName() << " at " << it.getCoord();
        if (n == Vec3s(0.0f)) { ++z; continue; }
        ASSERT_NEAR(n.length(), 1.0f, 1e-5f) << g.getName() << " at " << it.getCoord();
    }
    if (zeros) *zeros = z;
}

} // namespace

TEST(Levels, EachStepAddsTheDocumentedWorldVarianceOnEveryAxis)
{
    // Level i+1 = level i convolved with a Gaussian of world sigma scale * 2^i on every axis,
    // whatever the spacing: stride * sigma-in-strides * spacing must be that length, so the
    // variances add up to levelSigma(scale, i)^2 = scale^2 (4^i - 1) / 3.
    for (const Vec3d spacing : {Vec3d(1.0), Vec3d(0.5), Vec3d(1.0, 1.0, 3.0), Vec3d(0.7, 2.5, 0.3)})
        for (double scale : {0.5, 1.0, 3.0}) {
            double var[3] = {0, 0, 0};
            for (int i = 0; i < 6; ++i) {
                const auto k = stack::levelKernel(scale, i, spacing);
                for (int a = 0; a < 3; ++a) {
                    const double world = k.stride[a] * k.sigma[a] * spacing[a];
                    EXPECT_NEAR(world, scale * std::ldexp(1.0, i), 1e-9 * world);
                    EXPECT_GE(k.stride[a], 1);
                    if (k.stride[a] > 1) {
                        EXPECT_TRUE(k.sigma[a] >= 2.0 / 3.0 && k.sigma[a] <= 4.0 / 3.0) << k.sigma[a];
                    }
                    var[a] += world * world;
                }
                for (int a = 0; a < 3; ++a)
                    EXPECT_NEAR(std::sqrt(var[a]), stack::levelSigma(scale, i + 1), 1e-9 * var[a]);
            }
        }
}

namespace {

/// A fully active field of unit normals over the box [-1, 1]^3 sampled n[0] x n[1] x n[2] (first
/// and last samples on the faces), varying on world lengths of about 0.1 to 1, so no mask edge
/// and no estimator enters: only the smoothing.
openvdb::Vec3SGrid::Ptr normalField(const std::array<int, 3>& n)
{
    auto g = openvdb::Vec3SGrid::create(Vec3s(0.0f));
    const Vec3d h(2.0 / (n[0] - 1), 2.0 / (n[1] - 1), 2.0 / (n[2] - 1));
    auto xf = openvdb::math::Transform::createLinearTransform(openvdb::Mat4d(
        h[0], 0.0, 0.0, 0.0, 0.0, h[1], 0.0, 0.0, 0.0, 0.0, h[2], 0.0, -1.0, -1.0, -1.0, 1.0));
    g->setTransform(xf);
    auto acc = g->getAccessor();
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) {
                const Vec3d w = xf->indexToWorld(Vec3d(i, j, k));
                Vec3d v(1.0, 0.7 * std::sin(7.0 * w[1] + 2.0 * w[2]), 0.7 * std::cos(9.0 * w[2] + 3.0 * w[0]));
                v.normalize();
                acc.setValue(openvdb::Coord(i, j, k), Vec3s(v));
            }
    return g;
}

/// Mean angle (degrees) between level L of two level sets at the voxels they share in world
/// space, over the interior (every coordinate within `inner` of the centre): voxel c of `a`
/// against voxel (c[0] * f[0], c[1] * f[1], c[2] * f[2]) of `b`.
double sharedAngle(const std::vector<openvdb::Vec3SGrid::Ptr>& a, const std::vector<openvdb::Vec3SGrid::Ptr>& b, int L,
                   const std::array<int, 3>& f, double inner)
{
    auto ba = b[size_t(L)]->getConstAccessor();
    double sum = 0;
    size_t n = 0;
    for (auto it = a[size_t(L)]->cbeginValueOn(); it; ++it) {
        const auto c = it.getCoord();
        const Vec3d w = a[size_t(L)]->indexToWorld(c);
        if (std::max({std::fabs(w[0]), std::fabs(w[1]), std::fabs(w[2])}) > inner) continue;
        const Vec3s p = *it, q = ba.getValue(openvdb::Coord(c[0] * f[0], c[1] * f[1], c[2] * f[2]));
        sum += std::acos(std::clamp(double(p.dot(q)), -1.0, 1.0)) * 180.0 / M_PI;
        ++n;
    }
    EXPECT_GT(n, 500u);
    return sum / double(std::max<size_t>(n, 1));
}

std::vector<openvdb::Vec3SGrid::Ptr> levelsOf(const std::array<int, 3>& n, stack::Filter f, double scale)
{
    stack::SmoothOptions o;
    o.filter = f;
    o.levels = 4;
    o.scale = scale;
    return stack::buildLevels(normalField(n), nullptr, o);
}

} // namespace

TEST(Levels, TheSameWorldScaleGivesTheSameLevelsAtHalfTheSpacing)
{
    // The field sampled at 41^3 and 81^3: voxel c of the first sits where voxel 2c of the second
    // does. With the scale in world units the levels agree there (up to the sampling of the
    // kernels); counted in voxels (the same scale per voxel, as before) they do not.
    const double h = 2.0 / 40, scale = h, inner = 1.0 - 3.0 * stack::levelSigma(scale, 3);
    for (auto f : {stack::Filter::Gaussian, stack::Filter::Bilateral}) {
        const auto c = levelsOf({41, 41, 41}, f, scale), w = levelsOf({81, 81, 81}, f, scale),
                   v = levelsOf({81, 81, 81}, f, scale / 2);
        for (int L = 1; L < 4; ++L) {
            const double world = sharedAngle(c, w, L, {2, 2, 2}, inner), voxels = sharedAngle(c, v, L, {2, 2, 2}, inner);
            std::printf("%s level %d: world scale %.3f deg, voxel scale %.3f deg\n", stack::filterName(f).c_str(), L, world, voxels);
            EXPECT_LT(world, 0.1 * voxels) << stack::filterName(f) << " level " << L;
        }
    }
}

TEST(Levels, AnisotropicVoxelsAreSmoothedIsotropicallyInWorldSpace)
{
    // The field sampled 1x1x1 (61^3) and 1x1x3 (61x61x21): voxel (i, j, k) of the second sits at
    // (i, j, 3k) of the first. Their levels must agree far better than one level differs from the
    // next (a kernel wrong by the factor 3 along z moves a level by about that much).
    const double h = 2.0 / 60, scale = 1.5 * h, inner = 1.0 - 3.0 * stack::levelSigma(scale, 3);
    for (auto f : {stack::Filter::Gaussian, stack::Filter::Bilateral}) {
        const auto a = levelsOf({61, 61, 21}, f, scale), i = levelsOf({61, 61, 61}, f, scale);
        for (int L = 2; L < 4; ++L) {
            const double across = sharedAngle(a, i, L, {1, 1, 3}, inner);
            // how far level L-1 -> L moves the normals, at the same voxels
            auto prev = i;
            prev[size_t(L)] = i[size_t(L - 1)];
            const double move = sharedAngle(i, prev, L, {1, 1, 1}, inner);
            std::printf("%s level %d: 1x1x3 vs 1x1x1 %.3f deg; level %d -> %d moves %.3f deg\n",
                        stack::filterName(f).c_str(), L, across, L - 1, L, move);
            EXPECT_LT(across, 0.15 * move) << stack::filterName(f) << " level " << L;
        }
    }
}

TEST(Levels, EveryTapOrDenseTapsKeepASpheresLevelsRadialWhereTheSparseTapsDoNot)
{
    // A shell of radial unit normals (radius 0.35 to 0.85 of [-1, 1]^3 at 64^3). Smoothed, every
    // level stays radial but for the mask's voxel steps; the difference between consecutive levels,
    // which exaggerated shading's scale terms amplify (a g = 24 at the defaults), is the error.
    // The cascade's coarse steps read taps 2 and 4 voxels apart and leave an axis-aligned pattern
    // there (docs/LOOK.md, the sphere's mottling); every tap (gaussian-direct) does not, nor do the
    // dense taps (9 an axis at half the stride, the default) of either cascade.
    const int N = 64;
    const double h = 2.0 / (N - 1);
    auto g = openvdb::Vec3SGrid::create(Vec3s(0.0f));
    g->setTransform(openvdb::math::Transform::createLinearTransform(openvdb::Mat4d(
        h, 0.0, 0.0, 0.0, 0.0, h, 0.0, 0.0, 0.0, 0.0, h, 0.0, -1.0, -1.0, -1.0, 1.0)));
    auto acc = g->getAccessor();
    for (int k = 0; k < N; ++k)
        for (int j = 0; j < N; ++j)
            for (int i = 0; i < N; ++i) {
                const Vec3d w = g->indexToWorld(Vec3d(i, j, k));
                if (w.length() < 0.35 || w.length() > 0.85) continue;
                acc.setValue(openvdb::Coord(i, j, k), Vec3s(w / w.length()));
            }
    // the sparse cascade against every tap; then dense taps against sparse
    auto err = [&](stack::Filter f, double& fromRadial, double& between, double& spread, bool dense = false) {
        stack::SmoothOptions o;
        o.filter = f;
        o.denseTaps = dense;
        o.levels = 4;
        o.scale = h;
        const auto L = stack::buildLevels(g->deepCopy(), nullptr, o);
        auto a2 = L[2]->getConstAccessor(), a3 = L[3]->getConstAccessor();
        double s1 = 0, s2 = 0, q2 = 0;
        size_t n = 0;
        for (auto it = L[3]->cbeginValueOn(); it; ++it) {
            const Vec3d w = L[3]->indexToWorld(it.getCoord());
            if (w.length() < 0.55 || w.length() > 0.65) continue; // mid-shell, away from the mask's faces
            const Vec3s n3 = a3.getValue(it.getCoord()), n2 = a2.getValue(it.getCoord());
            const Vec3s r(w / w.length());
            s1 += std::acos(std::clamp(double(n3.dot(r)), -1.0, 1.0));
            const double b = std::acos(std::clamp(double(n3.dot(n2)), -1.0, 1.0));
            s2 += b;
            q2 += b * b;
            ++n;
        }
        ASSERT_GT(n, 5000u);
        fromRadial = s1 / double(n) * 180.0 / M_PI;
        between = s2 / double(n) * 180.0 / M_PI;
        spread = std::sqrt(std::max(0.0, q2 / double(n) - (s2 / double(n)) * (s2 / double(n)))) * 180.0 / M_PI;
    };
    double cr = 0, cb = 0, cs = 0, dr = 0, db = 0, ds = 0;
    err(stack::Filter::Gaussian, cr, cb, cs, false);
    err(stack::Filter::GaussianDirect, dr, db, ds);
    std::printf("level 3 from radial: cascade %.4f deg, direct %.4f deg; level 2 to 3: cascade %.4f (sd %.4f), "
                "direct %.4f (sd %.4f) deg\n", cr, dr, cb, cs, db, ds);
    // measured: about 0.7x on each (docs/LOOK.md); the part left is the mask's voxel steps
    EXPECT_LT(db, 0.8 * cb) << "every tap: consecutive levels of a sphere agree more closely";
    EXPECT_LT(ds, 0.8 * cs) << "... and vary less from voxel to voxel";
    EXPECT_LT(dr, 0.8 * cr) << "every tap: the coarsest level stays closer to radial";
    // dense taps (9 an axis at half the stride, the default) do the same for both cascades:
    // measured 0.69x (Gaussian) and 0.3x (bilateral) on each
    for (auto f : {stack::Filter::Gaussian, stack::Filter::Bilateral}) {
        double r0 = 0, b0 = 0, s0 = 0, r1 = 0, b1 = 0, s1 = 0;
        err(f, r0, b0, s0, false);
        err(f, r1, b1, s1, true);
        std::printf("%s: sparse / dense taps: from radial %.4f / %.4f, level 2 to 3 %.4f / %.4f (sd %.4f / %.4f) deg\n",
                    stack::filterName(f).c_str(), r0, r1, b0, b1, s0, s1);
        EXPECT_LT(b1, 0.8 * b0) << stack::filterName(f);
        EXPECT_LT(s1, 0.8 * s0) << stack::filterName(f);
        EXPECT_LT(r1, 0.8 * r0) << stack::filterName(f);
    }
}

TEST(Levels, TheBilateralKernelGivesTheSameLevelsWithAndWithoutAvx2)
{
    // the row kernel is built for AVX2 + FMA and for the baseline; EXSHADE_NO_AVX2 picks the second
    // (on a machine without AVX2 both runs take it). Plain and joint, dense and sparse taps.
    const auto vol = grids::sample(grids::torus(), {48, 48, 48});
    for (bool dense : {true, false})
        for (double ds : {0.0, 0.1}) {
            stack::PrepOptions o;
            o.smooth.filter = stack::Filter::Bilateral;
            o.smooth.denseTaps = dense;
            o.smooth.densitySigma = ds;
            ::unsetenv("EXSHADE_NO_AVX2");
            const auto a = stack::prepare(vol, o).stack.levels;
            ::setenv("EXSHADE_NO_AVX2", "1", 1);
            const auto b = stack::prepare(vol, o).stack.levels;
            ::unsetenv("EXSHADE_NO_AVX2");
            ASSERT_EQ(a.size(), b.size());
            for (size_t L = 1; L < a.size(); ++L) {
                auto bb = b[L]->getConstAccessor();
                size_t n = 0;
                for (auto it = a[L]->cbeginValueOn(); it; ++it, ++n)
                    ASSERT_LT((*it - bb.getValue(it.getCoord())).length(), 1e-5f)
                        << "level " << L << (dense ? " dense" : " sparse") << " density sigma " << ds;
                ASSERT_GT(n, 1000u);
            }
        }
}

TEST(Levels, APlaneKeepsItsNormalAtEveryLevelForBothFilters)
{
    // rho = 0.5 + 0.5 y: all normals are +y; smoothing must not move them (n_i = n_{i+1}).
    const auto vol = grids::sample(grids::ramp(), {32, 32, 32});
    for (auto f : {stack::Filter::Gaussian, stack::Filter::Bilateral}) {
        auto r = prep(vol, f);
        ASSERT_EQ(r.stack.levels.size(), 4u);
        for (const auto& l : r.stack.levels)
            for (auto it = l->cbeginValueOn(); it; ++it) {
                ASSERT_NEAR((*it)[1], 1.0f, 1e-5f) << l->getName();
                ASSERT_NEAR((*it)[0], 0.0f, 1e-5f) << l->getName();
            }
    }
}

TEST(Levels, BilateralKeepsACreaseThatGaussianRoundsOff)
{
    // A cube's edges are creases. Near an edge (within 3 voxels, outside the corners) the true
    // normal is the nearer face's; measure the angular error of level 3 for both filters.
    const auto scene = grids::cube(0.5, 0.06);
    const auto vol = grids::sample(scene, {64, 64, 64});
    double meanErr[2];
    int k = 0;
    for (auto f : {stack::Filter::Gaussian, stack::Filter::Bilateral}) {
        auto r = prep(vol, f);
        const auto& l3 = *r.stack.levels[3];
        std::vector<double> errs;
        const double h = vol.density->voxelSize()[0];
        for (auto it = l3.cbeginValueOn(); it; ++it) {
            const Vec3d p = l3.indexToWorld(it.getCoord());
            const double v = scene.value(p);
            if (v < 0.2 || v > 0.8) continue;
            const Vec3d a(std::fabs(p.x()), std::fabs(p.y()), std::fabs(p.z()));
            // sort the axes by |coordinate|: the largest is the face the point lies on; the
            // second within 1.5..4 voxels of the face means near an edge; the third far from it
            // (no corner).
            int o[3] = {0, 1, 2};
            std::sort(o, o + 3, [&](int i, int j) { return a[i] > a[j]; });
            const int ax = o[0];
            const double fromEdge = 0.5 - a[o[1]];
            if (fromEdge < 1.5 * h || fromEdge > 4 * h || a[o[2]] > 0.5 - 6 * h) continue;
            Vec3d truth(0.0);
            truth[ax] = p[ax] > 0 ? -1.0 : 1.0; // density falls outward: gradient points inward
            errs.push_back(tst::angleDeg(Vec3d(*it), truth));
        }
        const auto s = tst::stats(errs);
        ASSERT_GT(s.count, 500u);
        std::printf("crease level 3 %-9s mean %.2f p95 %.2f (n=%zu)\n", stack::filterName(f).c_str(), s.mean, s.p95, s.count);
        meanErr[k++] = s.mean;
    }
    // measured with the default range sigma 0.5: gaussian 13.6, bilateral 1.5 degrees mean
    EXPECT_GT(meanErr[0], 5.0) << "the scene no longer tests a crease";
    EXPECT_LT(meanErr[1], 0.2 * meanErr[0]);
}

TEST(Degenerate, ThinShellPlateauAndSheetGiveNoNaN)
{
    const char* names[] = {"thin-shell", "plateau", "sheet"};
    for (const char* name : names)
        for (auto f : {stack::Filter::Gaussian, stack::Filter::Bilateral}) {
            const auto vol = grids::sample(grids::sceneByName(name), {64, 64, 64});
            auto r = prep(vol, f, 5);
            for (const auto& l : r.stack.levels) {
                size_t zeros = 0;
                expectUnitOrZero(*l, &zeros);
                if (std::string(name) == "plateau" && l == r.stack.levels[0]) {
                    EXPECT_GT(zeros, 1000u) << "the plateau's inside has no gradient";
                }
            }
        }
}

TEST(Degenerate, ThinShellNormalsDoNotFlipOrCancel)
{
    // In a one-voxel shell the normals on the two sides point in opposite directions. With the
    // facing guard the smoothed level keeps each side's direction: nothing cancels to zero and
    // every level-3 normal stays within 20 degrees of its level-0 normal.
    const auto vol = grids::sample(grids::thinShell(0.6, 0.04), {96, 96, 96});
    for (auto f : {stack::Filter::Gaussian, stack::Filter::Bilateral}) {
        auto r = prep(vol, f);
        auto a0 = r.stack.levels[0]->getConstAccessor();
        std::vector<double> errs;
        for (auto it = r.stack.levels[3]->cbeginValueOn(); it; ++it) {
            const Vec3s n0 = a0.getValue(it.getCoord());
            if (n0 == Vec3s(0.0f)) continue;
            errs.push_back(tst::angleDeg(Vec3d(*it), Vec3d(n0)));
        }
        const auto s = tst::stats(errs);
        EXPECT_LT(s.p95, 20.0) << stack::filterName(f);
    }
}

TEST(StackFile, WriteThenReadIsExactMetadataIncluded)
{
    const auto vol = grids::sample(grids::torus(), {40, 40, 40});
    auto r = prep(vol, stack::Filter::Bilateral, 3);
    r.stack.info.toolVersion = "test";
    r.stack.info.commandLine = "exshade-prep torus -o x.vdb";
    const std::string dir = tst::tempDir("stackfile");
    const std::string path = dir + "/torus.vdb";
    stack::writeStack(path, r.stack);
    ASSERT_TRUE(stack::isStackFile(path));
    const auto back = stack::readStack(path);
    EXPECT_EQ(back.info.estimator, r.stack.info.estimator);
    EXPECT_EQ(back.info.filter, "bilateral");
    EXPECT_EQ(back.info.commandLine, r.stack.info.commandLine);
    EXPECT_EQ(back.info.levelSigmas, r.stack.info.levelSigmas);
    EXPECT_EQ(back.info.thresholdLo, r.stack.info.thresholdLo);
    EXPECT_EQ(back.info.p99, r.stack.info.p99);
    ASSERT_EQ(back.levels.size(), 3u);
    EXPECT_EQ(back.density->getGridClass(), openvdb::GRID_FOG_VOLUME);
    EXPECT_EQ(back.gradient->getVectorType(), openvdb::VEC_COVARIANT);
    EXPECT_EQ(back.levels[1]->getVectorType(), openvdb::VEC_COVARIANT_NORMALIZE);
    EXPECT_TRUE(back.density->tree().hasSameTopology(r.stack.density->tree()));
    auto same = [](const auto& a, const auto& b) {
        auto acc = b.getConstAccessor();
        for (auto it = a.cbeginValueOn(); it; ++it)
            if (!(acc.getValue(it.getCoord()) == *it) || !acc.isValueOn(it.getCoord())) return false;
        return a.activeVoxelCount() == b.activeVoxelCount();
    };
    EXPECT_TRUE(same(*r.stack.density, *back.density));
    EXPECT_TRUE(same(*r.stack.gradient, *back.gradient));
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(same(*r.stack.levels[i], *back.levels[i])) << i;
    EXPECT_EQ(back.density->transform(), r.stack.density->transform());
}

TEST(StackFile, HalfPrecisionIsSmallerAndClose)
{
    const auto vol = grids::sample(grids::torus(), {48, 48, 48});
    auto r = prep(vol, stack::Filter::Gaussian, 3);
    const std::string dir = tst::tempDir("stackhalf");
    stack::writeStack(dir + "/full.vdb", r.stack);
    r.stack.info.half = true;
    stack::writeStack(dir + "/half.vdb", r.stack);
    std::string out;
    tst::run("stat -c %s " + dir + "/full.vdb " + dir + "/half.vdb", &out);
    long full = 0, half = 0;
    std::sscanf(out.c_str(), "%ld %ld", &full, &half);
    EXPECT_LT(half, full * 0.75);
    const auto back = stack::readStack(dir + "/half.vdb");
    EXPECT_TRUE(back.info.half);
    auto acc = back.levels[2]->getConstAccessor();
    for (auto it = r.stack.levels[2]->cbeginValueOn(); it; ++it)
        ASSERT_LT((Vec3d(acc.getValue(it.getCoord())) - Vec3d(*it)).length(), 2e-3);
}

TEST(StackFile, AMissingLevelIsReported)
{
    const auto vol = grids::sample(grids::sphere(), {32, 32, 32});
    auto r = prep(vol, stack::Filter::Gaussian, 3);
    const std::string dir = tst::tempDir("stackmissing");
    stack::writeStack(dir + "/s.vdb", r.stack);
    // rewrite without level 2, keeping the metadata that promises 3 levels
    tst::rewriteVdb(dir + "/s.vdb", dir + "/s.vdb", tst::withoutGrid("normal_level_2"));
    try {
        stack::readStack(dir + "/s.vdb");
        FAIL() << "no error";
    } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find("normal_level_2"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("s.vdb"), std::string::npos) << e.what();
    }
}

TEST(StackFile, MetadataNumbersThatAreNotNumbersAreOneFileError)
{
    // found by fuzz_vdb: a level-sigma list holding a non-number made std::stod throw an untyped
    // std::invalid_argument; a NaN threshold would make a NaN transfer function
    const auto vol = grids::sample(grids::sphere(), {24, 24, 24});
    auto r = prep(vol, stack::Filter::Gaussian, 2);
    const std::string dir = tst::tempDir("stackmetanum");
    const std::pair<std::string, std::function<void(stack::Stack&)>> cases[] = {
        {"exshade_level_sigmas", [](stack::Stack& s) { s.info.levelSigmas.clear(); s.info.levelSigmas.push_back(-1.0); }},
        {"exshade_visible_p99", [](stack::Stack& s) { s.info.p99 = std::nan(""); }},
        {"exshade_threshold_lo", [](stack::Stack& s) { s.info.thresholdLo = INFINITY; }},
        {"exshade_up", [](stack::Stack& s) { s.info.up = {0.0, 0.0, 0.0}; }},
    };
    for (const auto& [key, spoil] : cases) {
        stack::Stack bad = r.stack;
        spoil(bad);
        const std::string path = dir + "/" + key + ".vdb";
        stack::writeStack(path, bad);
        try {
            stack::readStack(path);
            FAIL() << key << ": no error";
        } catch (const FileError& e) {
            EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        }
    }
    // and the text the fuzzer wrote: not a number at all
    stack::Stack text = r.stack;
    const std::string path = dir + "/text.vdb";
    stack::writeStack(path, text);
    {
        openvdb::io::File f(path);
        f.open();
        auto meta = f.getMetadata();
        auto grids = f.getGrids();
        f.close();
        meta->removeMeta("exshade_level_sigmas");
        meta->insertMeta("exshade_level_sigmas", openvdb::StringMetadata("0.5,x1"));
        io::writeVdbAtomically(path, openvdb::GridCPtrVec(grids->begin(), grids->end()), *meta);
    }
    try {
        stack::readStack(path);
        FAIL() << "no error";
    } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find("'x1'"), std::string::npos) << e.what();
    }
}

TEST(Determinism, OneThreadAndAllThreadsMakeTheSameStack)
{
    const auto vol = grids::sample(grids::torus(), {48, 48, 48});
    stack::PrepResult one, all;
    tbb::task_arena single(1);
    single.execute([&] { one = prep(vol, stack::Filter::Bilateral); });
    all = prep(vol, stack::Filter::Bilateral);
    for (size_t i = 0; i < one.stack.levels.size(); ++i) {
        auto acc = all.stack.levels[i]->getConstAccessor();
        size_t n = 0;
        for (auto it = one.stack.levels[i]->cbeginValueOn(); it; ++it, ++n)
            ASSERT_EQ(*it, acc.getValue(it.getCoord())) << "level " << i;
        EXPECT_EQ(n, all.stack.levels[i]->activeVoxelCount());
    }
}

TEST(Levels, JointBilateralReducesToThePlainOneForAWideDensitySigmaAndCutsAcrossAStepForANarrowOne)
{
    const auto vol = grids::sample(grids::step(0.05), {48, 48, 48});
    stack::PrepOptions plain, wide, narrow;
    wide.smooth.densitySigma = 1e6;
    narrow.smooth.densitySigma = 0.02;
    const auto a = stack::prepare(vol, plain).stack, b = stack::prepare(vol, wide).stack, c = stack::prepare(vol, narrow).stack;
    auto bacc = b.levels[3]->getConstAccessor(), cacc = c.levels[3]->getConstAccessor();
    double differs = 0;
    size_t n = 0;
    for (auto it = a.levels[3]->cbeginValueOn(); it; ++it, ++n) {
        ASSERT_LT((Vec3d(*it) - Vec3d(bacc.getValue(it.getCoord()))).length(), 1e-5) << it.getCoord();
        differs += (Vec3d(*it) - Vec3d(cacc.getValue(it.getCoord()))).length() > 1e-3;
    }
    expectUnitOrZero(*c.levels[3]);
    EXPECT_GT(differs / n, 0.05) << "a narrow density sigma changes the smoothing";
}

TEST(StackFile, EachSmoothingParameterHasOneDefault)
{
    // the stack's record, and what readStack assumes for a file without the key, are the
    // smoothing options' own defaults
    const stack::SmoothOptions so;
    const stack::StackInfo si;
    EXPECT_EQ(si.scale, so.scale);
    EXPECT_EQ(si.rangeSigma, so.rangeSigma);
    EXPECT_EQ(si.densitySigma, so.densitySigma);
    const auto vol = grids::sample(grids::sphere(), {24, 24, 24});
    auto r = prep(vol, stack::Filter::Gaussian, 2);
    r.stack.info.rangeSigma = 0.123; // what the file says, then taken away
    r.stack.info.scale = 0.77;
    const std::string dir = tst::tempDir("defaults");
    stack::writeStack(dir + "/a.vdb", r.stack);
    openvdb::io::File in(dir + "/a.vdb");
    in.open();
    auto grids = in.getGrids();
    auto meta = in.getMetadata();
    in.close();
    meta->removeMeta("exshade_range_sigma");
    meta->removeMeta("exshade_scale");
    openvdb::io::File out(dir + "/b.vdb");
    out.write(*grids, *meta);
    out.close();
    const auto back = stack::readStack(dir + "/b.vdb");
    EXPECT_EQ(back.info.rangeSigma, so.rangeSigma);
    EXPECT_EQ(back.info.scale, so.scale);
}

TEST(StackFile, TheTapsAreRecordedAndAFileWithoutTheKeyHadSparseTaps)
{
    const auto vol = grids::sample(grids::sphere(), {24, 24, 24});
    auto r = prep(vol, stack::Filter::Gaussian, 2);
    EXPECT_EQ(r.stack.info.denseTaps, stack::SmoothOptions{}.denseTaps);
    r.stack.info.denseTaps = !stack::SmoothOptions{}.denseTaps;
    const std::string dir = tst::tempDir("taps");
    stack::writeStack(dir + "/a.vdb", r.stack);
    EXPECT_EQ(stack::readStack(dir + "/a.vdb").info.denseTaps, !stack::SmoothOptions{}.denseTaps);
    openvdb::io::File in(dir + "/a.vdb");
    in.open();
    auto grids = in.getGrids();
    auto meta = in.getMetadata();
    in.close();
    meta->removeMeta("exshade_dense_taps"); // a stack written before dense taps existed
    openvdb::io::File out(dir + "/b.vdb");
    out.write(*grids, *meta);
    out.close();
    EXPECT_FALSE(stack::readStack(dir + "/b.vdb").info.denseTaps);
}

TEST(StackFile, TheWorldFrameIsRecorded)
{
    const auto vol = grids::sample(grids::sphere(), {24, 24, 24});
    auto v = vol;
    v.frame = io::Frame::RAS;
    v.frameSource = "sform";
    auto r = stack::prepare(v, stack::PrepOptions{});
    const std::string dir = tst::tempDir("frame");
    stack::writeStack(dir + "/a.vdb", r.stack);
    const auto back = stack::readStack(dir + "/a.vdb");
    EXPECT_EQ(back.info.frame, "RAS");
    EXPECT_EQ(back.info.frameSource, "sform");
    // a stack read again as a .vdb input keeps its frame
    EXPECT_EQ(io::readVdb(dir + "/a.vdb", "").frame, io::Frame::RAS);
}
