// exshade/render/shade/normals.h — shading normals from blended gradients.
// Contract: a shading normal is the negated normalized gradient (density grows inward), in world
// space; a gradient of length below 1e-6 gives the zero normal (no direction: every term 0).
// shadingNormals4 computes 4 records' normals in 4-float lanes with shadingNormal's operations in
// the same order (common/lanes.h: each lane gets shadingNormal's bits).
#pragma once
#include "common/inline.h"
#include "common/lanes.h"
#include <openvdb/openvdb.h>
#include <glm/glm.hpp>
#include <cmath>

namespace exshade::render::detail {

EXSHADE_ALWAYS_INLINE glm::vec3 shadingNormal(const openvdb::Vec3s& g) // per shaded sample and level: inlined
{
    const float len2 = g.lengthSqr();
    if (!(len2 > 1e-12f)) return glm::vec3(0.0f);
    const float inv = -1.0f / std::sqrt(len2);
    return glm::vec3(g[0] * inv, g[1] * inv, g[2] * inv);
}

/// shadingNormal of the L levels of 4 gradient records at once: n[i] lane j is level i of records[j].
template<int L>
EXSHADE_ALWAYS_INLINE void shadingNormals4(const openvdb::Vec3s* const records[4], lanes::F4 (*n)[3])
{
    using lanes::F4;
    for (int i = 0; i < L; ++i) {
        F4 g[3];
        for (int a = 0; a < 3; ++a) g[a] = F4{records[0][i][a], records[1][i][a], records[2][i][a], records[3][i][a]};
        const F4 len2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
        const lanes::I4 some = len2 > lanes::splat(1e-12f);
        const F4 inv = lanes::splat(-1.0f) / lanes::sqrt(len2);
        for (int a = 0; a < 3; ++a) n[i][a] = lanes::select(some, g[a] * inv, lanes::splat(0.0f));
    }
}

} // namespace exshade::render::detail
