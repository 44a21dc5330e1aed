// exshade/render/march/dense_walk.h — a ray's walk over every point of its sample lattice.
// Contract: LatticeWalk's interface (begin, visit, density, site, jumps) without skipping:
// visit() hands its visitor every lattice index of the span in increasing order, each with its
// point, until the visitor returns true; density() reads the density tree (trilinear, through an
// accessor that keeps the last cell's 8 voxels). It is the reference the skipping walk's images
// are tested against (--no-skip): the same lattice, so the same samples wherever a cell can be
// visible. One walker per thread.
#pragma once
#include "render/march/lattice.h"
#include "render/march/sample_site.h"
#include "render/march/sampler.h"
#include "common/inline.h"
#include <openvdb/openvdb.h>
#include <cstdint>

namespace exshade::render {

class DenseWalk {
public:
    explicit DenseWalk(const openvdb::FloatGrid& density) : mDensity(density) {}

    /// Starts a ray: its lattice (kept by reference: it must outlive the walk) and [k0, k1].
    void begin(const RayLattice& lattice, int64_t k0, int64_t k1)
    {
        mLat = &lattice;
        mK0 = k0;
        mK1 = k1;
    }
    /// Calls fn(k, p, -1) for each k in [k0, k1] until fn returns true.
    template<bool RareExits = false, class Visit>
    EXSHADE_ALWAYS_INLINE void visit(Visit&& fn)
    {
        RayLattice::Fixed P[3];
        mLat->at(mK0, P);
        for (int64_t k = mK0; k <= mK1; ++k) {
            if (fn(k, RayLattice::point(P), -1)) break;
            mLat->step(P);
        }
    }
    EXSHADE_ALWAYS_INLINE float density(const LatticePoint& p, int) { return mDensity(p.cell, p.u, p.v, p.w); }
    SampleSite site(int) const { return SampleSite{}; }
    uint64_t jumps() const { return 0; }

private:
    Trilinear<openvdb::FloatGrid> mDensity;
    const RayLattice* mLat = nullptr;
    int64_t mK0 = 0, mK1 = -1;
};

} // namespace exshade::render
