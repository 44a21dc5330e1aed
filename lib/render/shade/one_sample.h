// exshade/render/shade/one_sample.h — the base of a shader that shades one sample at a time.
// Contract: a shader of one lane (kBatch 1: none, lit, toon) defines
//   float shadeOne(const LatticePoint& p, double t, const SampleSite& site, glm::vec3& n0, float* terms);
// the shade of the sample at lattice point p, distance t, with its normal in n0 (and, for a model
// with terms, its terms). The integrator calls it as it meets each sample (integrate/ray_sums.h:
// the same sums as a batch of one); a shader of kBatch > 1 is fed by push() and run() instead.
#pragma once
#include <openvdb/openvdb.h>

namespace exshade::render::detail {

struct OneSample {
    static constexpr int kBatch = 1;
    int termCount() const { return 0; }
    void beginRay(const openvdb::Vec3d&, const openvdb::Vec3d&) {}
};

} // namespace exshade::render::detail
