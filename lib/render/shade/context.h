// exshade/render/shade/context.h — what every shader of one frame reads, built once per frame.
// Contract: the scene's normal pack, the shading parameters with the level count resolved, the
// light in world space and the point of interest's falloff; a shader reads these and nothing
// else (not the render options), so a shading model is its own file in shade/ and a line of the
// integrator's dispatch (integrate/march_models.h).
#pragma once
#include "render/scene/normal_pack.h"
#include "shading/shading.h"
#include <openvdb/openvdb.h>
#include <glm/glm.hpp>
#include <cmath>
#include <optional>

namespace exshade::render {
class Scene;
struct RenderOptions;
} // namespace exshade::render

namespace exshade::render::detail {

/// The point of interest's falloff (Rusinkiewicz et al. 2006): exp(-d^2 / 2 r^2) at world
/// distance d from the point; without a point, 1 everywhere (`on` false, never evaluated).
struct Focus {
    bool on = false;
    openvdb::Vec3d point;
    double invTwoR2 = 0.0;
    Focus() = default;
    Focus(const std::optional<glm::dvec3>& p, double radius)
        : on(bool(p)), point(p ? openvdb::Vec3d(p->x, p->y, p->z) : openvdb::Vec3d(0.0)),
          invTwoR2(p ? 1.0 / (2.0 * radius * radius) : 0.0) {}
    /// The falloff at distance t along the ray o + t d (world space).
    float at(const openvdb::Vec3d& o, const openvdb::Vec3d& d, double t) const
    {
        return float(std::exp(-(o + t * d - point).lengthSqr() * invTwoR2));
    }
};

struct FrameContext {
    /// The frame of `options` on `scene` with these parameters (their level count resolved) and
    /// this world-space unit light: the scene's normal pack and the options' point of interest.
    FrameContext(const Scene& scene, const RenderOptions& options, const shading::Params& params, const glm::vec3& light);
    const NormalPack& normals;
    shading::Params params;
    glm::vec3 light; ///< world space, unit
    Focus focus;
    int level = 0;   ///< lit and toon: the stack level they shade with (the pack's first)
};

} // namespace exshade::render::detail
