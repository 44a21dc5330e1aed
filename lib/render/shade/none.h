// exshade/render/shade/none.h — unshaded: every sample's colour as the transfer function gives it.
#pragma once
#include "render/shade/context.h"
#include "render/march/lattice.h"
#include "render/march/sample_site.h"
#include "render/shade/one_sample.h"
#include "common/inline.h"

namespace exshade::render::detail {

struct ShadeNone : OneSample {
    static constexpr bool kNormals = false; ///< no N plane sums
    explicit ShadeNone(const FrameContext&) {}
    EXSHADE_ALWAYS_INLINE float shadeOne(const LatticePoint&, double, const SampleSite&, glm::vec3& n0, float*)
    {
        n0 = glm::vec3(0.0f);
        return 1.0f;
    }
};

} // namespace exshade::render::detail
