// exshade/render/march/sample_site.h — where a walk found a sample, for the shaders' fetches.
// Contract: the DensityBricks brick of the walk's leaf (-1: none), that leaf's origin, and the
// sample's cell's offset in that brick (DensityBricks::offset) when the walk knows it (the
// cell lies in its leaf), else -1. Without the offset the brick is a hint: a shader's fetch
// checks that the sample's cell lies in that leaf (scene/normal_pack.h).
#pragma once
#include <openvdb/openvdb.h>
#include <cstdint>

namespace exshade::render {

struct SampleSite {
    int32_t brick = -1;
    openvdb::Coord origin;
    int32_t offset = -1;
};

} // namespace exshade::render
