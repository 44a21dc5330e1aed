// exshade/render/shade/one_sample.h — the batch interface for a shader that shades one sample at a time.
// Contract: the integrator feeds every shader the same way (integrate/integrator.h): push() a
// sample into the next of kBatch lanes, run() shades the lanes pushed and empties the batch. A
// shader of one lane (none, lit, toon) derives from OneSample and defines
//   float shadeOne(const LatticePoint& p, double t, const SampleSite& site, glm::vec3& n0);
// push() keeps the sample, run() shades it. No term layers (only exaggerated shading has terms).
#pragma once
#include "common/inline.h"
#include "render/march/lattice.h"
#include "render/march/sample_site.h"
#include <glm/glm.hpp>

namespace exshade::render::detail {

template<class Derived>
struct OneSample {
    static constexpr int kBatch = 1;
    int termCount() const { return 0; }
    void beginRay(const openvdb::Vec3d&, const openvdb::Vec3d&) {}
    EXSHADE_ALWAYS_INLINE int push(const LatticePoint& p, double t, const SampleSite& site)
    {
        mP = p;
        mT = t;
        mSite = site;
        mCount = 1;
        return 0;
    }
    int pending() const { return mCount; }
    /// Lane 0's shade s[0] and, with n0, its normal n0[0].
    EXSHADE_ALWAYS_INLINE void run(float* s, glm::vec3* n0, float (*)[kBatch])
    {
        glm::vec3 n;
        s[0] = static_cast<Derived*>(this)->shadeOne(mP, mT, mSite, n);
        if (n0) n0[0] = n;
        mCount = 0;
    }

private:
    LatticePoint mP;
    double mT = 0.0;
    SampleSite mSite;
    int mCount = 0;
};

} // namespace exshade::render::detail
