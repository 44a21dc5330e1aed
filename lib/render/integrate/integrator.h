// exshade/render/integrate/integrator.h — front-to-back compositing along each pixel's ray.
// Contract: Integrator<Walk, S, Layers, Aux> marches tiles of the image: each tile row's rays are
// set up together (march/row_rays.h), each ray's lattice points are those its Walk visits
// (march/walk.h with skipping: exactly the points in active occupancy cells; march/dense_walk.h
// without: every one; the occupancy is built so that the points skipped have zero opacity, so
// the image is the same), and each sample's opacity comes from the step-corrected table and its
// colour from the table times the shader's shade; compositing is front to back with early
// termination at the options' opacity (RaySums: the opacity at once, the colours when the
// shader's batch is shaded, in sample order). The loop is templated on the walk, the shader, the
// term layers and the depth and N sums (Aux: only when a plane beyond the colour is asked for),
// so it carries no invariant branch. Tiles are independent: the image does not depend on which
// thread marches which tile.
#pragma once
#include "common/progress.h"
#include "render/integrate/ray_sums.h"
#include "render/march/dense_walk.h"
#include "render/march/row_rays.h"
#include "render/march/walk.h"
#include "render/renderer.h"
#include "render/shade/context.h"
#include <tbb/blocked_range.h>
#include <cstdint>

namespace exshade::render::detail {

struct TileStats {
    uint64_t samples = 0, shaded = 0, jumps = 0;
};

/// What a frame's tiles share: the scene, the options, the shaders' context and the image.
struct FrameJob {
    const Scene& scene;
    const RenderOptions& options;
    const FrameContext& context;
    const Camera& camera;
    image::Image& image;
    int tilesX, tile;
};

/// A tile's walk over the scene: the skipping one through the occupancy (its blocks from the
/// bricks, or gathered from the density), or the dense one over every lattice point.
template<class Walk>
Walk walkFor(const Scene& s);
template<>
inline LatticeWalk walkFor<LatticeWalk>(const Scene& s)
{
    return LatticeWalk(s.occupancy().tree(), &s.bricks(), &s.leafMap(), &s.stack().density->tree());
}
template<>
inline DenseWalk walkFor<DenseWalk>(const Scene& s)
{
    return DenseWalk(*s.stack().density);
}

template<class Walk, class S, bool Layers, bool Aux>
class Integrator {
public:
    static constexpr bool kSkip = std::is_same_v<Walk, LatticeWalk>;
    static constexpr int B = S::kBatch;

    explicit Integrator(const FrameJob& job)
        : mJob(job), mScene(job.scene), mTable(job.scene.table()), mDt(job.scene.stepWorld()),
          mStopAt(stopOpacity(job.options.termination)),
          mRows(job.scene.stack().density->transform(), mDt, job.scene.indexBox(), kSkip ? &job.scene.marchBox() : nullptr,
                std::max(job.tile, 1)) {}

    /// Marches every pixel of the tiles in r, adding its work to ts and a step per tile to bar.
    void tiles(const tbb::blocked_range<int>& r, TileStats& ts, Progress& bar)
    {
        if (kSkip && !mScene.anyVisible()) { // every pixel stays clear
            bar.add(uint64_t(r.size()));
            return;
        }
        // the walk and the shader are the task's locals (their state on its stack, as the loop's)
        Walk walk = walkFor<Walk>(mScene);
        S shade(mJob.context);
        const int nterms = Layers ? shade.termCount() : 0;
        const int W = mJob.camera.width(), H = mJob.camera.height(), tile = mJob.tile;
        for (int ti = r.begin(); ti != r.end(); ++ti) {
            const int x0 = (ti % mJob.tilesX) * tile, y0 = (ti / mJob.tilesX) * tile;
            for (int py = y0; py < std::min(H, y0 + tile); ++py) {
                const int nrays = mRows.setup(mJob.camera, x0, py, std::min(W, x0 + tile) - x0);
                for (int i = 0; i < nrays; ++i)
                    ray(mRows.at(i), size_t(py) * size_t(W) + size_t(mRows.at(i).px), walk, shade, nterms);
            }
            bar.add(1);
        }
        ts.samples += mSamples;
        ts.shaded += mShaded;
        ts.jumps += walk.jumps();
        mSamples = mShaded = 0;
    }

private:
    /// One ray: its samples composited front to back into pixel pi.
    EXSHADE_ALWAYS_INLINE void ray(const RaySetup& rs, size_t pi, Walk& walk, S& shade, int nterms)
    {
        // the loop's invariants in locals: no load through this in the loop
        const TransferTable& table = mTable;
        const double dt = mDt;
        const float stopAt = mStopAt;
        shade.beginRay(rs.ow, rs.dw);
        RaySums<B, Layers, Aux> sums;
        uint64_t nSamples = 0, nShaded = 0; // in registers, added to the totals at the end
        // one sample at lattice index k, point p (its cell at `offset` in the walk's leaf block);
        // true once the ray's opacity reaches the termination. No call in it: a call would keep
        // the ray's sums in memory, every vector register being the caller's to save.
        const auto sample = [&](int64_t k, const LatticePoint& p, int offset) EXSHADE_ALWAYS_INLINE_LAMBDA {
            const double t = double(k) * dt;
            const float v = walk.density(p, offset);
            ++nSamples;
            const auto c = table(v);
            if (c[3] <= 0.0f) return false;
            ++nShaded;
            const float w = (1.0f - sums.A) * c[3];
            if constexpr (B == 1) {
                sums.addOne(shade, p, t, walk.site(offset), w, &c[0]);
            } else { // the shade later, with the batch's other lanes
                const int j = shade.push(p, t, walk.site(offset));
                sums.add(j, w, &c[0], t);
                if (j + 1 == B) sums.flush(shade, nterms);
            }
            return sums.A >= stopAt;
        };
        walk.begin(rs.lattice, rs.k0, rs.k1);
        walk.template visit<B == 1 && !S::kNormals>(sample); // the unshaded: the leaf's exit is rare (march/walk.h)
        if constexpr (B > 1) {
            if (shade.pending() > 0) sums.flush(shade, nterms);
        }
        sums.write(mJob.image, pi, size_t(mJob.camera.width()) * mJob.camera.height() * 3, nterms, mJob.options.sums);
        mSamples += nSamples;
        mShaded += nShaded;
    }

    const FrameJob& mJob;
    const Scene& mScene;
    const TransferTable& mTable;
    const double mDt;
    const float mStopAt; ///< a float compare in the loop
    RowRays mRows;
    uint64_t mSamples = 0, mShaded = 0;
};

} // namespace exshade::render::detail
