// exshade/render/shade/one_level.h — lit or toon shading with one normal level.
// Contract: the level is read from the scene's normal pack, whose records begin with it (a scene
// built for lit or toon packs that one level: Scene::check); the shade is shading::lit or
// shading::toon of the blended gradient's normal. One sample at a time: batched like exaggerated
// shading, lit measured 1.04x slower.
#pragma once
#include "render/shade/context.h"
#include "render/shade/normals.h"
#include "render/march/lattice.h"
#include "render/march/sample_site.h"
#include "render/shade/one_sample.h"
#include "common/inline.h"
#include <stdexcept>

namespace exshade::render::detail {

/// The frame's normal pack, checked to hold `count` levels beginning with stack level `first`
/// (render() checks the scene first; this keeps a shader from ever reading a pack that is not there).
inline const NormalPack& packHolding(const FrameContext& f, int first, int count)
{
    const NormalPack& pack = f.normals;
    if (!pack.index || pack.levels < count || pack.firstLevel != first)
        throw std::logic_error("shader: the scene's normal pack does not hold the levels it shades with");
    return pack;
}

template<bool Toon>
struct ShadeOneLevel : OneSample {
    static constexpr bool kNormals = true;
    PackedTrilinear packed;
    shading::Params params;
    glm::vec3 light;
    explicit ShadeOneLevel(const FrameContext& f) : packed(packHolding(f, f.level, 1)), params(f.params), light(f.light) {}
    EXSHADE_ALWAYS_INLINE float shadeOne(const LatticePoint& p, double, const SampleSite& site, glm::vec3& n0, float*)
    {
        openvdb::Vec3s g;
        packed.levels<1>(p.cell, p.u, p.v, p.w, &g, site.brick, site.origin, site.offset);
        n0 = shadingNormal(g);
        return Toon ? shading::toon(n0, light, params) : shading::lit(n0, light, params);
    }
};

} // namespace exshade::render::detail
