#include "render/scene/scene.h"
#include "stack/coarsen.h"
#include "common/error.h"
#include "render/scene/occupancy.h"
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

namespace exshade::render {

using namespace openvdb;

void SceneOptions::validate() const
{
    if (!(step >= 0.01 && step <= 16.0)) throw UsageError("--step must be in [0.01, 16] voxels");
    if (level < 0 || level >= shading::kMaxLevels) throw UsageError("--level must be in [0, 7]");
    if (levels < 0 || levels > shading::kMaxLevels) throw UsageError("--levels must be in [1, 8]");
    if (level != 0 && model != shading::Model::Lit && model != shading::Model::Toon)
        throw UsageError("--level applies to --shading lit and toon (exaggerated reads levels 0 .. --levels - 1)");
}

void SceneOptions::validateFor(const stack::Stack& s) const
{
    validate();
    if (model == shading::Model::Exaggerated && levels > int(s.levels.size()))
        throw UsageError("--levels " + std::to_string(levels) + ": the stack holds " + std::to_string(s.levels.size()));
    if ((model == shading::Model::Lit || model == shading::Model::Toon) && level >= int(s.levels.size()))
        throw UsageError("--level " + std::to_string(level) + ": the stack holds levels 0 to " +
                         std::to_string(int(s.levels.size()) - 1));
}

int SceneOptions::levelsIn(const stack::Stack& s) const
{
    return std::min<int>(levels ? levels : shading::kMaxLevels, int(s.levels.size()));
}

Scene::Scene(std::shared_ptr<const stack::Stack> shared, const TransferFunction& tf, const SceneOptions& options)
    : mStack(std::move(shared)), mOptions(options), mTable(tf, options.step)
{
    build(nullptr);
}

Scene::Scene(std::shared_ptr<const stack::Stack> shared, const TransferFunction& tf, const SceneOptions& options,
             const WholeOf& whole)
    : mStack(std::move(shared)), mOptions(options), mTable(tf, options.step)
{
    build(&whole);
}

void Scene::build(const WholeOf* whole)
{
    const SceneOptions& options = mOptions;
    if (!mStack) throw Error("render: Scene needs a stack");
    const stack::Stack& s = *mStack;
    options.validateFor(s);
    const FloatGrid& d = *s.density;
    for (size_t i = 0; i < s.levels.size(); ++i) { // level 0 on the density's grid, the others on it or coarser
        const int f = stack::levelFactor(s.levels[i]->transform(), d.transform());
        if (f == 0 || (i == 0 && f != 1))
            throw Error("stack level '" + s.levels[i]->getName() + "' has a transform other than the density's" +
                        (i == 0 ? "" : " or a power-of-two coarsening of it"));
    }
    const Vec3d vs = d.voxelSize();
    mStepWorld = options.step * std::min({vs[0], vs[1], vs[2]});
    frameBounds(whole);
    buildSkipping(whole);
    buildNormals();
}

void Scene::check(const SceneOptions& f) const
{
    if (f.step != mOptions.step)
        throw Error("render: the scene was built for step " + std::to_string(mOptions.step) + ", the frame asks for " +
                    std::to_string(f.step) + ": build a Scene for it");
    // the normals the frame's model reads must be in the pack (a scene built for exaggerated
    // shading holds levels 0 .. levels - 1, so lit and toon at level 0 and fewer levels read it too)
    const bool oneLevel = f.model == shading::Model::Lit || f.model == shading::Model::Toon;
    const int need = f.model == shading::Model::Exaggerated ? f.levelsIn(*mStack) : oneLevel ? 1 : 0;
    const int first = oneLevel ? f.level : 0;
    if (need > 0 && (mPack.levels < need || mPack.firstLevel != first))
        throw Error("render: the scene was not built for " + shading::modelName(f.model) + " shading with " +
                    (oneLevel ? "level " + std::to_string(f.level) : std::to_string(need) + " levels") +
                    ": build a Scene for it");
}

/// The index box and the world bounds the default camera frames.
void Scene::frameBounds(const WholeOf* whole)
{
    const stack::Stack& s = *mStack;
    const FloatGrid& d = *s.density;
    const CoordBBox cb = whole ? whole->densityBox : d.evalActiveVoxelBoundingBox();
    if (cb.empty()) throw Error("the density grid has no active voxels");
    mIndexBox = BBoxd(cb.min().asVec3d(), cb.max().asVec3d());
    // The camera frames the normal set N (the visible voxels and their 1-voxel rim), which does
    // not depend on the estimator's radius as the stored density's box does.
    CoordBBox fb = whole ? whole->normalBox : s.levels.empty() ? cb : s.levels[0]->evalActiveVoxelBoundingBox();
    if (fb.empty()) fb = cb;
    mWorldMin = glm::dvec3(INFINITY);
    mWorldMax = glm::dvec3(-INFINITY);
    for (int c = 0; c < 8; ++c) {
        const Vec3d p((c & 1) ? fb.max()[0] : fb.min()[0], (c & 2) ? fb.max()[1] : fb.min()[1], (c & 4) ? fb.max()[2] : fb.min()[2]);
        const Vec3d w = d.indexToWorld(p);
        mWorldMin = glm::min(mWorldMin, glm::dvec3(w[0], w[1], w[2]));
        mWorldMax = glm::max(mWorldMax, glm::dvec3(w[0], w[1], w[2]));
    }
}

/// The occupancy, the density bricks and the leaf map, and the box skipping rays are clipped to.
void Scene::buildSkipping(const WholeOf* whole)
{
    const FloatGrid& d = *mStack->density;
    // the density blocks the occupancy build gathers become the walk's bricks (and the pack's
    // record indices per brick, as many bytes again): none past the budget, the walk then
    // gathers each leaf's block when it enters it
    DensityBricks::Collector blocks(mOptions.brickBytes);
    std::optional<OccupancyRegion> region;
    if (whole) region = OccupancyRegion{whole->cells, whole->densityBox};
    mOcc = buildOccupancy(d, mTable, blocks.sink(), region ? &*region : nullptr);
    const bool overflowed = blocks.overflowed();
    mBricks = blocks.finish();
    if (mBricks.empty() && !overflowed && mOcc->tree().leafCount() > 0) // the background shows: none gathered
        mBricks = DensityBricks(d, mOcc->tree(), mOptions.brickBytes);
    mLeafMap = LeafMap(mOcc->tree(), mBricks);
    // rays are clipped to the density's box and to the cells that can be visible: a sample p
    // with floor(p) outside the occupancy's box has zero opacity, with skipping or without
    const CoordBBox ob = mOcc->evalActiveVoxelBoundingBox();
    if (ob.empty()) {
        mVisible = false; // nothing can be visible: no ray is marched
        return;
    }
    const Vec3d lo = maxComponent(mIndexBox.min(), ob.min().asVec3d());
    const Vec3d hi = minComponent(mIndexBox.max(), ob.max().asVec3d() + Vec3d(1.0));
    mVisible = lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2];
    mMarchBox = BBoxd(lo, hi);
}

/// The normal pack: for exaggerated shading the levels in use, interleaved per voxel; for lit
/// and toon the one level they shade with (its records found through the bricks, as the density
/// is, instead of the level's tree).
void Scene::buildNormals()
{
    const stack::Stack& s = *mStack;
    if (mOptions.model == shading::Model::Exaggerated) {
        mPack = buildNormalPack(*s.levels[0], s.levels, mOptions.levelsIn(s));
        attachBricks(mPack, mBricks); // the record indices of each brick's cells, for the skipping walk
    } else if (mOptions.model != shading::Model::None && size_t(mOptions.level) < s.levels.size()) {
        const auto& level = s.levels[size_t(mOptions.level)];
        // on its own active set when it is on the density's grid (a coarse level: level 0's)
        const bool fine = stack::levelFactor(level->transform(), s.density->transform()) == 1;
        mPack = buildNormalPack(fine ? *level : *s.levels[0], {level}, 1, mOptions.level);
        attachBricks(mPack, mBricks);
    }
}

} // namespace exshade::render
