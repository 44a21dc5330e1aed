// exshade/render/scene/scene.h — what the renderer reads, built once for the scene-level choices.
// Contract: a Scene is a stack with what its SceneOptions need built once: the transfer table
// for the step, the occupancy (skipping) tree for the transfer function, the density bricks and
// the leaf map the walk reads, and a normal pack (exaggerated shading: the levels in use
// interleaved per voxel; lit and toon: the one level they shade with; none: nothing). Everything
// else (camera, light, shading parameters, point of interest, planes, termination) is a frame's
// choice: render() draws any number of frames of one Scene, on any thread, and a new Scene is
// needed only when a scene-level choice changes (transfer function, step, model, levels in use).
// Shares ownership of the stack, so the stack lives as long as any Scene that reads it.
// Read-only after construction.
#pragma once
#include "render/scene/density_bricks.h"
#include "render/scene/leaf_map.h"
#include "render/scene/normal_pack.h"
#include "render/scene/transfer_function.h"
#include "shading/shading.h"
#include "stack/stack_file.h"
#include <openvdb/openvdb.h>
#include <glm/glm.hpp>
#include <cstddef>
#include <memory>

namespace exshade::render {

/// The choices a Scene is built for.
struct SceneOptions {
    shading::Model model = shading::Model::Exaggerated;
    double step = 0.5; ///< sample spacing in voxels (of the smallest spacing)
    int level = 0;     ///< lit and toon: the normal level they shade with
    int levels = 0;    ///< exaggerated: the normal levels in use, 1 to 8 (0: all the stack holds)
    /// The most bytes the density bricks may take (scene/density_bricks.h; the normal pack's
    /// record numbers per brick take as many again). Over it the scene builds none, and the walk
    /// gathers each leaf's block as it enters it (march/block_source.h): the same image, more work.
    size_t brickBytes = size_t(512) << 20;
    /// UsageError, naming the option, on a value out of range or a choice that does not apply.
    void validate() const;
    /// validate(), and the levels `stack` holds for `levels` and `level`.
    void validateFor(const stack::Stack& stack) const;
    /// The exaggerated levels a scene of `stack` uses (levels, or all the stack holds, at most 8).
    int levelsIn(const stack::Stack& stack) const;
};

/// A scene that is one part of a whole stack (a distributed render, docs/ARCHITECTURE.md): the
/// part's grids hold its owned box grown by a one-voxel halo, and its frames composite exactly
/// the whole's lattice points whose cells lie in `cells`, on the whole's lattice, framed as the
/// whole is.
struct WholeOf {
    openvdb::CoordBBox cells;      ///< the cells (floor of a sample) this part composites
    openvdb::CoordBBox densityBox; ///< the whole density's active box (it anchors each ray's lattice)
    openvdb::CoordBBox normalBox;  ///< the whole level 0's active box (the default camera frames it)
};

class Scene {
public:
    /// Throws Error when `stack` is null, level 0's transform differs from the density's or another
    /// level's is neither the density's nor a power-of-two coarsening of it, or the
    /// density has no active voxels; UsageError when the options do not fit the stack.
    Scene(std::shared_ptr<const stack::Stack> stack, const TransferFunction& tf, const SceneOptions& options);
    /// A scene of one part of a whole (WholeOf): its occupancy holds only the part's cells, its
    /// index box and world bounds are the whole's.
    Scene(std::shared_ptr<const stack::Stack> stack, const TransferFunction& tf, const SceneOptions& options,
          const WholeOf& whole);
    const stack::Stack& stack() const { return *mStack; }
    const std::shared_ptr<const stack::Stack>& sharedStack() const { return mStack; }
    const SceneOptions& options() const { return mOptions; }
    /// Error unless the scene holds what a frame of these choices reads: its step, and the normal
    /// levels its model shades with (a frame of other choices needs its own Scene).
    void check(const SceneOptions& frame) const;
    const openvdb::MaskGrid& occupancy() const { return *mOcc; }
    /// The density around each occupancy leaf, for the skipping walk (empty if over the budget).
    const DensityBricks& bricks() const { return mBricks; }
    /// The occupancy's leaves as a dense index, numbered as the bricks (empty if too wide).
    const LeafMap& leafMap() const { return mLeafMap; }
    const TransferTable& table() const { return mTable; }
    const NormalPack& normals() const { return mPack; }
    /// The world bounds the default camera frames: the normal set's (visible voxels + 1).
    glm::dvec3 worldMin() const { return mWorldMin; }
    glm::dvec3 worldMax() const { return mWorldMax; }
    /// The density's active index box (voxel centres).
    const openvdb::BBoxd& indexBox() const { return mIndexBox; }
    /// The index box skipping rays are clipped to: the density's box and the occupancy's cells (a
    /// sample outside it has zero opacity). Meaningful only when anyVisible().
    const openvdb::BBoxd& marchBox() const { return mMarchBox; }
    /// False when no cell can be visible (an empty occupancy): no ray needs marching.
    bool anyVisible() const { return mVisible; }
    double stepWorld() const { return mStepWorld; }
    double step() const { return mOptions.step; }

private:
    void build(const WholeOf* whole);
    void frameBounds(const WholeOf* whole);
    void buildSkipping(const WholeOf* whole);
    void buildNormals();

    std::shared_ptr<const stack::Stack> mStack;
    SceneOptions mOptions;
    TransferTable mTable;
    openvdb::MaskGrid::Ptr mOcc;
    DensityBricks mBricks;
    LeafMap mLeafMap;
    NormalPack mPack;
    openvdb::BBoxd mIndexBox, mMarchBox;
    bool mVisible = true;
    glm::dvec3 mWorldMin, mWorldMax;
    double mStepWorld = 0.0;
};

} // namespace exshade::render
