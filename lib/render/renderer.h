// exshade/render/renderer.h — the ray-marcher: clip, skip, sample, shade, composite.
// Contract (docs/ARCHITECTURE.md, "Rendering invariants"):
//   - every ray is clipped to the density's active bounding box before marching;
//   - samples sit on one lattice per ray, t_k = k dt from the eye, so skipping empty space changes
//     the work and never the image;
//   - empty space is skipped through an occupancy tree: an OpenVDB mask tree whose active voxels
//     are the cells (the 8 voxels a trilinear sample blends) that the transfer function can make
//     visible, decided from each cell's min/max; a missing node of any level (8^3, 128^3,
//     4096^3) is crossed in one jump, an empty cell inside a leaf costs one bit test;
//   - opacity is corrected for the step; compositing is front to back with early termination;
//   - tiles run in parallel, one set of accessors per tile; the image is the same for any thread
//     count. No allocation, exception or virtual call per sample.
// Shading normals are the negated normalized gradients (density grows inward), in world space.
#pragma once
#include "image/image.h"
#include "render/camera.h"
#include "render/density_bricks.h"
#include "render/leaf_map.h"
#include "render/normal_pack.h"
#include "render/sampler.h"
#include "render/transfer_function.h"
#include "shading/shading.h"
#include "stack/stack_file.h"
#include <openvdb/openvdb.h>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace exshade::render {

class Scene;

struct RenderOptions {
    shading::Model model = shading::Model::Exaggerated;
    shading::Params shade;
    double step = 0.5;                        ///< sample spacing in voxels (of the smallest spacing)
    bool skip = true;                         ///< empty-space skipping (off: --no-skip)
    glm::dvec3 light{-1.0, 1.0, 1.0};         ///< camera space: toward the light (upper left, front)
    double termination = 0.998;               ///< early ray termination at this opacity
    bool progress = false;                    ///< a progress bar on stderr (for work over a second)
    int level = 0;                            ///< lit and toon: the normal level they shade with
    /// Point of interest (Rusinkiewicz et al. 2006): the scale terms' weights fall off as
    /// exp(-d^2 / 2 r^2) with the world distance d of the sample from `focus`; the base coat keeps
    /// its weight. No focus: the weights hold everywhere.
    std::optional<glm::dvec3> focus;
    double focusRadius = 0.0;                 ///< r, world units; 0: a quarter of the scene's world diagonal
    /// r for a frame of `scene`: focusRadius, or its default when 0.
    double focusRadiusFor(const Scene& scene) const;
    bool termLayers = false;                  ///< exaggerated: fill Image::albedo and Image::terms
    /// Fill Image::normal (else it stays empty) and Image::depth (else empty): an image's planes
    /// only where they are written.
    bool normalLayer = true, depthLayer = true;
    /// The most bytes the scene's density bricks may take (render/density_bricks.h; the normal
    /// pack's record numbers per brick take as many again). Over it the scene builds none, and
    /// the skipping marcher gathers each leaf's block as it enters it (render/traversal.h): the
    /// same image, more work per leaf.
    size_t brickBytes = size_t(512) << 20;
    void validate() const;
};

using image::Image;

struct RenderStats {
    uint64_t samples = 0;     ///< density evaluations
    uint64_t shaded = 0;      ///< samples with opacity > 0, shaded
    uint64_t jumps = 0;       ///< empty nodes crossed in one jump
    double seconds = 0;
};

/// What the renderer reads: a stack, with what one set of options needs built once: the transfer
/// table for the step, the skipping tree for the transfer function and a normal pack: for
/// exaggerated shading the levels in use interleaved per voxel, for lit and toon the one level
/// they shade with, for none nothing. Shares ownership of the stack (a shared_ptr), so
/// the stack lives as long as any Scene that reads it. Read-only after construction (render() may run on several threads or frames, with
/// options that differ only in the camera-independent parts it checks).
class Scene {
public:
    /// Throws Error when `stack` is null, a level's transform differs from the density's, or the
    /// density has no active voxels.
    Scene(std::shared_ptr<const stack::Stack> stack, const TransferFunction& tf, const RenderOptions& options);
    const stack::Stack& stack() const { return *mStack; }
    const std::shared_ptr<const stack::Stack>& sharedStack() const { return mStack; }
    const openvdb::MaskGrid& occupancy() const { return *mOcc; }
    /// The density around each occupancy leaf, for the skipping marcher (empty if too large).
    const DensityBricks& bricks() const { return mBricks; }
    /// The occupancy's leaves as a dense index, numbered as the bricks (empty if too wide).
    const LeafMap& leafMap() const { return mLeafMap; }
    const TransferTable& table() const { return mTable; }
    const NormalPack& normals() const { return mPack; }
    /// The world bounds the default camera frames: the normal set's (visible voxels + 1).
    glm::dvec3 worldMin() const { return mWorldMin; }
    glm::dvec3 worldMax() const { return mWorldMax; }
    /// The density's active index box (voxel centres).
    openvdb::BBoxd indexBox() const { return mIndexBox; }
    /// The index box skipping rays are clipped to: the density's box and the occupancy's cells (a
    /// sample outside it has zero opacity). Meaningful only when anyVisible().
    openvdb::BBoxd marchBox() const { return mMarchBox; }
    /// False when no cell can be visible (an empty occupancy): no ray needs marching.
    bool anyVisible() const { return mVisible; }
    double stepWorld() const { return mStepWorld; }
    double step() const { return mStep; }

private:
    std::shared_ptr<const stack::Stack> mStack;
    TransferTable mTable;
    openvdb::MaskGrid::Ptr mOcc;
    DensityBricks mBricks;
    LeafMap mLeafMap;
    NormalPack mPack;
    openvdb::BBoxd mIndexBox, mMarchBox;
    bool mVisible = true;
    glm::dvec3 mWorldMin, mWorldMax;
    double mStep, mStepWorld;
};

/// The camera for a scene: its world bounds, and the stack's frame (RAS+ views) and up axis.
Camera cameraFor(const Scene& scene, const CameraOptions& options);

Image render(const Scene& scene, const Camera& camera, const RenderOptions& options, RenderStats* stats = nullptr);

} // namespace exshade::render
