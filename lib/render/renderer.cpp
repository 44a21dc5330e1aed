#include "render/renderer.h"
#include "common/error.h"
#include "common/progress.h"
#include "render/integrator.h"
#include "render/occupancy.h"
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <cmath>
#include <optional>
#include <utility>

namespace exshade::render {

using namespace openvdb;

void RenderOptions::validate() const
{
    if (!(step >= 0.01 && step <= 16.0)) throw UsageError("--step must be in [0.01, 16] voxels");
    if (!(glm::length(light) > 0.0) || !std::isfinite(glm::length(light))) throw UsageError("--light must be a non-zero vector");
    shade.validate();
    if (level < 0 || level >= shading::kMaxLevels) throw UsageError("--level must be in [0, 7]");
    if (focus && !(focusRadius >= 0.0 && std::isfinite(focusRadius)))
        throw UsageError("--focus-radius must be >= 0 (0: a quarter of the scene's diagonal)");
    if (focus && !(std::isfinite((*focus).x) && std::isfinite((*focus).y) && std::isfinite((*focus).z)))
        throw UsageError("--focus must be a finite point");
    if (!(termination > 0.5 && termination <= 1.0)) throw UsageError("--termination must be in (0.5, 1]");
}

double RenderOptions::focusRadiusFor(const Scene& scene) const
{
    // at least a step: a scene of one voxel has no diagonal, and a zero radius no falloff
    return focusRadius > 0.0 ? focusRadius
                             : std::max(scene.stepWorld(), 0.25 * glm::length(scene.worldMax() - scene.worldMin()));
}

namespace {

/// The number of normal levels a render with these options reads.
int levelsUsed(const RenderOptions& o, const stack::Stack& s)
{
    return std::min<int>(o.shade.levels ? o.shade.levels : shading::kMaxLevels, int(s.levels.size()));
}

} // namespace

Scene::Scene(std::shared_ptr<const stack::Stack> shared, const TransferFunction& tf, const RenderOptions& options)
    : mStack(std::move(shared)), mTable(tf, options.step), mStep(options.step)
{
    if (!mStack) throw Error("render: Scene needs a stack");
    const stack::Stack& s = *mStack;
    options.validate();
    const double step = options.step;
    const FloatGrid& d = *s.density;
    for (const auto& l : s.levels)
        if (!(l->transform() == d.transform()))
            throw Error("stack level '" + l->getName() + "' has a transform other than the density's");
    const Vec3d vs = d.voxelSize();
    mStepWorld = step * std::min({vs[0], vs[1], vs[2]});
    const CoordBBox cb = d.evalActiveVoxelBoundingBox();
    if (cb.empty()) throw Error("the density grid has no active voxels");
    mIndexBox = BBoxd(cb.min().asVec3d(), cb.max().asVec3d());
    // The camera frames the normal set N (the visible voxels and their 1-voxel rim), which does
    // not depend on the estimator's radius as the stored density's box does.
    CoordBBox fb = s.levels.empty() ? cb : s.levels[0]->evalActiveVoxelBoundingBox();
    if (fb.empty()) fb = cb;
    mWorldMin = glm::dvec3(INFINITY);
    mWorldMax = glm::dvec3(-INFINITY);
    for (int c = 0; c < 8; ++c) {
        const Vec3d p((c & 1) ? fb.max()[0] : fb.min()[0], (c & 2) ? fb.max()[1] : fb.min()[1], (c & 4) ? fb.max()[2] : fb.min()[2]);
        const Vec3d w = d.indexToWorld(p);
        mWorldMin = glm::min(mWorldMin, glm::dvec3(w[0], w[1], w[2]));
        mWorldMax = glm::max(mWorldMax, glm::dvec3(w[0], w[1], w[2]));
    }

    // the density blocks the occupancy build gathers become the marcher's bricks (render/density_bricks.h;
    // and the pack's record indices per brick, as many bytes again): none past options.brickBytes
    // (512 MiB), the walk then gathers each leaf's block when it enters it
    const size_t brickBytes = options.brickBytes;
    {
        DensityBricks::Collector blocks(brickBytes);
        mOcc = buildOccupancy(d, mTable, blocks.sink());
        const bool overflowed = blocks.overflowed();
        mBricks = blocks.finish();
        if (mBricks.empty() && !overflowed && mOcc->tree().leafCount() > 0) // the background shows: none gathered
            mBricks = DensityBricks(d, mOcc->tree(), brickBytes);
    }
    mLeafMap = LeafMap(mOcc->tree(), mBricks);
    // rays are clipped to the density's box and to the cells that can be visible: a sample p
    // with floor(p) outside the occupancy's box has zero opacity, with skipping or without
    const CoordBBox ob = mOcc->evalActiveVoxelBoundingBox();
    if (ob.empty()) {
        mVisible = false; // nothing can be visible: no ray is marched
    } else {
        const Vec3d lo = maxComponent(mIndexBox.min(), ob.min().asVec3d());
        const Vec3d hi = minComponent(mIndexBox.max(), ob.max().asVec3d() + Vec3d(1.0));
        mVisible = lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2];
        mMarchBox = BBoxd(lo, hi);
    }
    // the normal pack: for exaggerated shading the levels in use, interleaved per voxel; for lit
    // and toon the one level they shade with (its records found through the bricks, as the
    // density is, instead of the level's tree)
    if (options.model == shading::Model::Exaggerated) {
        mPack = buildNormalPack(s.levels, levelsUsed(options, s));
        attachBricks(mPack, mBricks); // the record indices of each brick's cells, for the skipping marcher
    } else if (options.model != shading::Model::None && size_t(options.level) < s.levels.size()) {
        mPack = buildNormalPack({s.levels[size_t(options.level)]}, 1, options.level);
        attachBricks(mPack, mBricks);
    }
}

Camera cameraFor(const Scene& scene, const CameraOptions& options)
{
    const auto& in = scene.stack().info;
    return Camera(options, scene.worldMin(), scene.worldMax(), glm::dvec3(in.up[0], in.up[1], in.up[2]),
                  in.frame == "RAS");
}

namespace {

using namespace detail;

template<class S, bool Skip, bool Layers, bool Aux>
void marchAll(const FrameContext& f, const Camera& camera, Image& img, tbb::enumerable_thread_specific<TileStats>& stats,
              Progress& bar, int tilesX, int tilesY, int tile)
{
    tbb::parallel_for(tbb::blocked_range<int>(0, tilesX * tilesY), [&](const tbb::blocked_range<int>& r) {
        marchTiles<S, Skip, Layers, Aux>(f, camera, r, tilesX, tile, img, stats.local(), bar);
    });
}

/// Shader S, with skipping or without, and with the depth and N planes' sums (Aux) only when
/// the options ask for a plane beyond the colour (term layers always have them).
template<class S, bool Layers>
void marchSkip(const FrameContext& f, const Camera& camera, Image& img, tbb::enumerable_thread_specific<TileStats>& stats,
               Progress& bar, int tilesX, int tilesY, int tile)
{
    const bool aux = Layers || f.options.depthLayer || f.options.normalLayer;
    if (aux) {
        if (f.options.skip) marchAll<S, true, Layers, true>(f, camera, img, stats, bar, tilesX, tilesY, tile);
        else marchAll<S, false, Layers, true>(f, camera, img, stats, bar, tilesX, tilesY, tile);
    } else if constexpr (!Layers) {
        if (f.options.skip) marchAll<S, true, false, false>(f, camera, img, stats, bar, tilesX, tilesY, tile);
        else marchAll<S, false, false, false>(f, camera, img, stats, bar, tilesX, tilesY, tile);
    }
}

/// Exaggerated shading with the frame's level count as a template argument (1 to kMaxLevels),
/// exact (Sh = ShadeExaggerated, with or without term layers) or pre-shaded (no layers).
template<template<int> class Sh, bool WithLayers, int... I>
void marchLevels(const FrameContext& f, const Camera& camera, Image& img, tbb::enumerable_thread_specific<TileStats>& stats,
                 Progress& bar, int tilesX, int tilesY, int tile, std::integer_sequence<int, I...>)
{
    const auto one = [&](auto levels) {
        constexpr int L = decltype(levels)::value;
        if constexpr (WithLayers) {
            if (f.options.termLayers) return marchSkip<Sh<L>, true>(f, camera, img, stats, bar, tilesX, tilesY, tile);
        }
        marchSkip<Sh<L>, false>(f, camera, img, stats, bar, tilesX, tilesY, tile);
    };
    const bool done = ((f.params.levels == I + 1 && (one(std::integral_constant<int, I + 1>()), true)) || ...);
    if (!done) throw Error("internal: exaggerated shading with " + std::to_string(f.params.levels) + " levels");
}

} // namespace

Image render(const Scene& scene, const Camera& camera, const RenderOptions& o, RenderStats* stats)
{
    o.validate();
    Timer timer;
    const auto& st = scene.stack();
    const int nlev = levelsUsed(o, st);
    if (o.model == shading::Model::Exaggerated && o.shade.levels > int(st.levels.size()))
        throw UsageError("exaggerated shading asks for " + std::to_string(o.shade.levels) + " levels, the stack holds " +
                         std::to_string(st.levels.size()));
    if ((o.model == shading::Model::Lit || o.model == shading::Model::Toon) && o.level >= int(st.levels.size()))
        throw UsageError("--level " + std::to_string(o.level) + ": the stack holds levels 0 to " + std::to_string(st.levels.size() - 1));
    if (o.termLayers && o.model != shading::Model::Exaggerated)
        throw UsageError("term layers exist for exaggerated shading only");
    if (o.step != scene.step()) throw Error("render: the scene was built for step " + std::to_string(scene.step()));
    if ((o.model == shading::Model::Lit || o.model == shading::Model::Toon) &&
        (scene.normals().levels < 1 || scene.normals().firstLevel != o.level))
        throw Error("render: the scene was not built for " + shading::modelName(o.model) + " shading with level " +
                    std::to_string(o.level));
    if (o.model == shading::Model::Exaggerated && (scene.normals().levels < nlev || scene.normals().firstLevel != 0))
        throw Error("render: the scene was not built for exaggerated shading with " + std::to_string(nlev) + " levels");
    FrameContext f{scene, o, o.shade, glm::vec3(glm::normalize(camera.toWorld(glm::normalize(o.light))))};
    f.params.levels = nlev;
    const int W = camera.width(), H = camera.height();

    Image img;
    img.width = W;
    img.height = H;
    img.rgba.assign(size_t(W) * H * 4, 0.0f);
    if (o.depthLayer) img.depth.assign(size_t(W) * H, 0.0f);
    if (o.normalLayer) img.normal.assign(size_t(W) * H * 3, 0.0f);
    if (o.termLayers) {
        img.termCount = nlev;
        img.albedo.assign(size_t(W) * H * 3, 0.0f);
        img.terms.assign(size_t(W) * H * 3 * nlev, 0.0f);
    }

    constexpr int kTile = 16;
    const int tx = (W + kTile - 1) / kTile, ty = (H + kTile - 1) / kTile;
    tbb::enumerable_thread_specific<TileStats> tstats;
    Progress bar("render", uint64_t(tx) * ty, o.progress);
    switch (o.model) {
    case shading::Model::None: marchSkip<ShadeNone, false>(f, camera, img, tstats, bar, tx, ty, kTile); break;
    case shading::Model::Lit: marchSkip<ShadeOneLevel<false>, false>(f, camera, img, tstats, bar, tx, ty, kTile); break;
    case shading::Model::Toon: marchSkip<ShadeOneLevel<true>, false>(f, camera, img, tstats, bar, tx, ty, kTile); break;
    case shading::Model::Exaggerated:
        marchLevels<ShadeExaggerated, true>(f, camera, img, tstats, bar, tx, ty, kTile,
                                            std::make_integer_sequence<int, shading::kMaxLevels>());
        break;
    }
    bar.finish();
    if (stats) {
        *stats = RenderStats{};
        for (const auto& t : tstats) {
            stats->samples += t.samples;
            stats->shaded += t.shaded;
            stats->jumps += t.jumps;
        }
        stats->seconds = timer.seconds();
    }
    return img;
}

} // namespace exshade::render
