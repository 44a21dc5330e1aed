// exshade/render/renderer.h — the renderer's public API: a Scene, a frame's options, render().
// The pipeline, one folder a step (docs/ARCHITECTURE.md):
//   scene/     what a Scene is built for once: transfer table, occupancy (skipping) tree, density
//              bricks, leaf map, normal pack;
//   march/     one ray's lattice and span, and the walks over it: hierarchical (skipping empty
//              space through the occupancy) and dense, with the density block source;
//   shade/     one shader per model, fed samples in batches, and the frame's context;
//   integrate/ the ray's front-to-back sums and the integrator loop over a frame's tiles.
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
#include "render/scene/scene.h"
#include "shading/shading.h"
#include <glm/glm.hpp>
#include <cstdint>
#include <optional>

namespace exshade::render {

/// A render's options: the scene-level choices its Scene must have been built for (SceneOptions),
/// and the frame's own.
struct RenderOptions : SceneOptions {
    shading::Params shade;                    ///< its level count is the scene's (levels)
    bool skip = true;                         ///< empty-space skipping (off: --no-skip)
    glm::dvec3 light{-1.0, 1.0, 1.0};         ///< camera space: toward the light (upper left, front)
    double termination = 0.998;               ///< early ray termination at this opacity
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
    /// A part's frame, to be composited with the other parts' (distributed/composite.h): the depth
    /// plane holds the opacity-weighted sum of distances (not divided by the opacity) and the
    /// normal plane the opacity-weighted sum of normals (not normalized).
    bool sums = false;
    bool progress = false;                    ///< a progress bar on stderr (for work over a second)
    /// Every rule of the shading, marching and layer options (UsageError naming the option): the
    /// one place they are checked, for the tools and for render().
    void validate() const;
    /// validate(), and the levels `stack` holds for --levels and --level.
    void validateFor(const stack::Stack& stack) const;
};

using image::Image;

struct RenderStats {
    uint64_t samples = 0;     ///< density evaluations
    uint64_t shaded = 0;      ///< samples with opacity > 0, shaded
    uint64_t jumps = 0;       ///< empty nodes crossed in one jump
    double seconds = 0;
};

/// The camera for a scene: its world bounds, and the stack's frame (RAS+ views) and up axis.
Camera cameraFor(const Scene& scene, const CameraOptions& options);

/// A frame of `scene` (built for the options' scene-level choices: Scene::check).
Image render(const Scene& scene, const Camera& camera, const RenderOptions& options, RenderStats* stats = nullptr);

/// render() into `image`, whose buffers are reused (a turntable's frames, a viewer's): the same
/// pixels as render() returns, with no allocation when the size and planes are unchanged.
void render(const Scene& scene, const Camera& camera, const RenderOptions& options, Image& image,
            RenderStats* stats = nullptr);

} // namespace exshade::render
