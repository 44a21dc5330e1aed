// exshade/render/pick.h — the point a pixel shows: where its ray's opacity reaches one half.
// Contract: the ray through image position (px, py) (pixels, y down; pixel centres at +0.5) is
// sampled at render()'s spacing (t_k = k dt from the eye, within the density's active index box;
// trilinear density through OpenVDB's BoxSampler, not the marcher's bricks; the scene's
// step-corrected transfer table), composited front to back, and the
// opacity's crossing of `opacity` is placed within its step (where (1 - A) falls to 1 - opacity,
// the sample's opacity spread evenly over the step). The opacity-weighted mean depth of the depth
// layer is not used: at an edge it lies in the empty space between a near and a far surface.
// Read-only; any thread.
#pragma once
#include "render/camera.h"
#include "render/scene/scene.h"
#include <glm/glm.hpp>
#include <optional>

namespace exshade::render {

/// The world point where the ray reaches `opacity`, in (0, 1); none when it never does.
std::optional<glm::dvec3> pick(const Scene& scene, const Camera& camera, double px, double py, double opacity = 0.5);

} // namespace exshade::render
