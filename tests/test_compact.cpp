// exshade tests: the compact stack (stack/coarsen.h, format 2): a coarsened level's grid tiles the
// density's, covers every trilinear read of the fine normal set, keeps a smooth field's direction;
// the rule refuses a level it would turn; a compact stack renders within the accuracy targets of
// the full-resolution one; a format-1 stack still reads and renders the same.
#include "common/error.h"
#include "grids/scenes.h"
#include "image/difference.h"
#include "render/renderer.h"
#include "stack/coarsen.h"
#include "stack/prepare.h"
#include "stack/stack_file.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <random>
#include <sys/stat.h>

using namespace exshade;
using openvdb::Coord;
using openvdb::Vec3d;

namespace {

stack::PrepResult prep(const io::Volume& v, bool full, double bound = stack::kCoarseBound)
{
    stack::PrepOptions o;
    o.fullResolution = full;
    o.coarseBound = bound;
    o.smooth.levels = 4;
    return stack::prepare(v, o);
}

render::Image draw(const stack::Stack& s, shading::Model model, double azimuth)
{
    auto st = std::make_shared<const stack::Stack>(s);
    render::RenderOptions ro;
    ro.model = model;
    ro.levels = ro.shade.levels = int(s.levels.size());
    ro.shade.weights = shading::schemeWeights(shading::kDefaultWeightScheme, s.info.levelSigmas, ro.shade.levels);
    const auto tf = render::TransferFunction::preset(
        "auto", render::ValueFrame::of(s.info.thresholdLo, s.info.p99, s.info.valueMin, s.info.valueMax));
    const render::Scene scene(st, tf, ro);
    render::CameraOptions co;
    co.width = co.height = 160;
    co.azimuth = azimuth;
    return render::render(scene, render::cameraFor(scene, co), ro);
}

/// `src` as `dst` (the same grids) with exshade_format_version `version`.
void withVersion(const std::string& src, const std::string& dst, int version)
{
    openvdb::io::File f(src);
    f.open(false);
    auto grids = f.getGrids();
    auto meta = f.getMetadata();
    f.close();
    meta->removeMeta("exshade_format_version");
    meta->insertMeta("exshade_format_version", openvdb::Int32Metadata(version));
    openvdb::io::File out(dst);
    out.write(*grids, *meta);
}

long fileSize(const std::string& p)
{
    struct stat sb;
    return ::stat(p.c_str(), &sb) == 0 ? long(sb.st_size) : -1;
}

} // namespace

TEST(Coarsen, TheCoarseGridTilesTheFineOne)
{
    // an anisotropic, rotated, shifted fine grid
    openvdb::Mat4d m = openvdb::Mat4d::identity();
    m.preScale(Vec3d(0.7, 1.1, 2.0));
    m.postRotate(openvdb::math::Z_AXIS, 0.3);
    m.postTranslate(Vec3d(-5.0, 2.5, 11.0));
    const auto fine = openvdb::math::Transform::createLinearTransform(m);
    for (const int f : {2, 4, 8}) {
        const auto coarse = stack::coarseTransform(*fine, f);
        EXPECT_EQ(stack::levelFactor(*coarse, *fine), f);
        for (const Coord j : {Coord(0), Coord(3, -2, 7), Coord(-11, 5, 1)}) {
            const Vec3d centre = fine->indexToWorld(j.asVec3d() * double(f) + Vec3d(0.5 * (f - 1)));
            EXPECT_LT((coarse->indexToWorld(j) - centre).length(), 1e-9) << f << " " << j;
        }
    }
    EXPECT_EQ(stack::levelFactor(*fine, *fine), 1);
    auto shifted = stack::coarseTransform(*fine, 2);
    shifted->postTranslate(Vec3d(0.1, 0.0, 0.0));
    EXPECT_EQ(stack::levelFactor(*shifted, *fine), 0);
}

TEST(Coarsen, EveryTrilinearReadOfTheFineSetIsActiveAndASmoothFieldKeepsItsDirection)
{
    const auto r = prep(grids::sample(grids::sphere(0.6, 0.3), {48, 48, 48}), true);
    const auto& fine = r.stack.levels[3];
    for (const int f : {2, 4}) {
        const auto coarse = stack::coarsen(fine, f);
        const double o = 0.5 * (f - 1);
        for (auto it = fine->cbeginValueOn(); it; ++it) {
            const Vec3d q = (it.getCoord().asVec3d() - Vec3d(o)) / double(f);
            const Coord c0(int(std::floor(q.x())), int(std::floor(q.y())), int(std::floor(q.z())));
            for (int k = 0; k < 8; ++k)
                ASSERT_TRUE(coarse->tree().isValueOn(c0.offsetBy(k & 1, (k >> 1) & 1, (k >> 2) & 1)))
                    << "factor " << f << ": fine voxel " << it.getCoord() << " reads an inactive coarse voxel";
        }
        EXPECT_LT(coarse->activeVoxelCount() * 4, fine->activeVoxelCount()) << f;
        const auto e = stack::coarseningError(*fine, *coarse, f);
        EXPECT_LT(e.mean, 3.0) << "factor " << f; // the sphere's field is smooth: it keeps its direction
        // unit length or zero, as every stored level
        for (auto it = coarse->cbeginValueOn(); it; ++it) {
            const double l = Vec3d(*it).length();
            ASSERT_TRUE(l == 0.0 || std::fabs(l - 1.0) < 1e-5) << l;
        }
    }
}

TEST(Coarsen, EachCoarseValueIsTheTentWeightedMeanOfItsFineNeighbours)
{
    // coarsen sums from the fine side (trilinear weights to the 8 coarse voxels around each fine
    // voxel); here each coarse voxel sums its (2f)^3 fine neighbours directly, with the tent
    // 1 - |x - c| / f of its centre c = f j + (f - 1) / 2, on a field that turns and has holes
    auto g = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    std::mt19937 rng(11);
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (int x = -13; x < 21; ++x)
        for (int y = -5; y < 19; ++y)
            for (int z = 3; z < 30; ++z) {
                if ((x * 7 + y * 3 + z) % 5 == 0) continue; // inactive holes
                openvdb::Vec3s v(1.0f + 0.4f * n(rng), 0.3f * n(rng), 0.5f + 0.3f * n(rng));
                g->tree().setValue(Coord(x, y, z), v / v.length());
            }
    for (const int f : {2, 4, 8, 16}) {
        const auto coarse = stack::coarsen(g, f);
        auto acc = g->getConstAccessor();
        size_t checked = 0;
        for (auto it = coarse->cbeginValueOn(); it; ++it, ++checked) {
            const Vec3d c = it.getCoord().asVec3d() * double(f) + Vec3d(0.5 * (f - 1));
            Vec3d sum(0.0);
            for (int x = int(std::floor(c[0] - f)); x <= int(std::ceil(c[0] + f)); ++x)
                for (int y = int(std::floor(c[1] - f)); y <= int(std::ceil(c[1] + f)); ++y)
                    for (int z = int(std::floor(c[2] - f)); z <= int(std::ceil(c[2] + f)); ++z) {
                        openvdb::Vec3s v;
                        if (!acc.probeValue(Coord(x, y, z), v)) continue;
                        double w = 1.0;
                        for (int a = 0; a < 3; ++a) w *= std::max(0.0, 1.0 - std::fabs(double(Coord(x, y, z)[a]) - c[a]) / f);
                        sum += w * Vec3d(v);
                    }
            const Vec3d want = sum.length() > 0.0 ? sum / sum.length() : Vec3d(0.0);
            ASSERT_LT((Vec3d(*it) - want).length(), 1e-6) << "factor " << f << " at " << it.getCoord();
        }
        EXPECT_GT(checked, 0u) << f;
    }
}

TEST(Coarsen, TheRuleKeepsALevelThatCoarseningWouldTurn)
{
    // a field that turns within a voxel (random directions): any coarsening turns it far beyond the bound
    auto g = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    std::mt19937 rng(7);
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (int x = 0; x < 24; ++x)
        for (int y = 0; y < 24; ++y)
            for (int z = 0; z < 24; ++z) {
                openvdb::Vec3s v(n(rng), n(rng), n(rng));
                g->tree().setValue(Coord(x, y, z), v / v.length());
            }
    EXPECT_EQ(stack::coarsenWithin(g, 4, stack::kCoarseBound), g);
    EXPECT_NE(stack::coarsenWithin(g, 4, 180.0), g); // no bound: the ratio alone decides
}

TEST(CompactStack, IsSmallerAndRendersWithinTheAccuracyTargetsOfTheFullOne)
{
    const std::string dir = tst::tempDir("compact");
    for (const auto& [name, volume] : {std::pair<std::string, io::Volume>{"sphere", grids::sample(grids::sphere(0.6, 0.3), {64, 64, 64})},
                                       {"torus", grids::sample(grids::torus(), {64, 64, 64})}}) {
        const auto full = prep(volume, true), compact = prep(volume, false);
        int coarsened = 0;
        for (size_t i = 1; i < compact.stack.levels.size(); ++i)
            coarsened += stack::levelFactor(compact.stack.levels[i]->transform(), compact.stack.density->transform()) > 1;
        EXPECT_GE(coarsened, 1) << name << ": a smooth field's coarse levels are coarsened";
        stack::writeStack(dir + "/full.vdb", full.stack);
        stack::writeStack(dir + "/compact.vdb", compact.stack);
        EXPECT_LT(double(fileSize(dir + "/compact.vdb")), 0.7 * double(fileSize(dir + "/full.vdb"))) << name;
        stack::StackReadOptions ro;
        ro.gradient = false;
        const auto a = stack::readStack(dir + "/full.vdb", ro), b = stack::readStack(dir + "/compact.vdb", ro);
        EXPECT_FALSE(b.gradient);
        for (const auto model : {shading::Model::Exaggerated, shading::Model::Lit})
            for (const double az : {0.0, 135.0}) {
                const auto d = image::difference(draw(a, model, az), draw(b, model, az));
                EXPECT_GT(d.covered, 2000u);
                EXPECT_LE(d.rms, 0.005) << name << " " << shading::modelName(model) << " " << az;
                EXPECT_LE(d.p999, 0.05) << name << " " << shading::modelName(model) << " " << az;
            }
    }
}

TEST(CompactStack, AFormat1StackStillReadsAndRendersTheSame)
{
    const std::string dir = tst::tempDir("format1");
    auto r = prep(grids::sample(grids::sphere(0.6, 0.3), {40, 40, 40}), true);
    r.stack.gradient = nullptr;
    stack::writeStack(dir + "/v2.vdb", r.stack);
    // the same grids under format 1's metadata, with the gradient it always held
    auto grad = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    grad->setName("gradient");
    tst::rewriteVdb(dir + "/v2.vdb", dir + "/v1.vdb", [&](openvdb::GridPtrVec& grids) { grids.push_back(grad); });
    withVersion(dir + "/v1.vdb", dir + "/v1.vdb", 1);
    const auto v1 = stack::readStack(dir + "/v1.vdb"), v2 = stack::readStack(dir + "/v2.vdb");
    EXPECT_EQ(v1.info.formatVersion, 1);
    EXPECT_TRUE(v1.gradient);
    EXPECT_EQ(draw(v1, shading::Model::Exaggerated, 30.0).rgba, draw(v2, shading::Model::Exaggerated, 30.0).rgba);
    // a version this exshade does not know is refused with what to do
    withVersion(dir + "/v2.vdb", dir + "/v3.vdb", 3);
    try {
        stack::readStack(dir + "/v3.vdb");
        FAIL() << "no error";
    } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find("re-make the stack with exshade-prep"), std::string::npos) << e.what();
    }
}
