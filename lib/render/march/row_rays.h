// exshade/render/march/row_rays.h — the rays of one tile row, set up together.
// Contract: for the pixels x0 .. x0 + n - 1 of row py, the camera's rays in world space and in the
// density's index space, each with its lattice (anchored in the index box: march/ray_span.h) and
// its span [k0, k1], cut to the march box when skipping; rays that meet nothing are dropped. One
// ray's set-up (camera ray, map to index space, two clips, lattice) is a chain of about 20
// divisions and a square root: staging it over the row's pixels lets the processor overlap the
// chains instead of waiting out each one. The formulas are raySpan's, so the spans are its spans.
#pragma once
#include "render/camera.h"
#include "render/march/lattice.h"
#include "render/march/ray_span.h"
#include <openvdb/openvdb.h>
#include <cstdint>
#include <vector>

namespace exshade::render::detail {

/// One ray to march: world origin and direction, its lattice, span and pixel column.
struct RaySetup {
    Vec3d ow, dw;
    RayLattice lattice;
    int64_t k0, k1;
    int px;
};

class RowRays {
public:
    /// Rays of rows of at most `width` pixels, mapped by `xf` (the density's transform) and
    /// clipped to `indexBox` and, when `marchBox` is given, to it.
    RowRays(const openvdb::math::Transform& xf, double dt, const BBoxd& indexBox, const BBoxd* marchBox, int width)
        : mXf(xf), mLinear(xf.isLinear()), mDt(dt), mBox(indexBox), mMarchBox(marchBox), mRays(size_t(width)),
          mOi(size_t(width)), mDi(size_t(width)), mKa(size_t(width)), mK0(size_t(width)), mK1(size_t(width)),
          mLive(size_t(width)), mCamera(size_t(width))
    {
        mI0 = xf.worldToIndex(Vec3d(0.0));
        mIx = xf.worldToIndex(Vec3d(1, 0, 0)) - mI0;
        mIy = xf.worldToIndex(Vec3d(0, 1, 0)) - mI0;
        mIz = xf.worldToIndex(Vec3d(0, 0, 1)) - mI0;
    }

    /// Sets up the rays of pixels x0 .. x0 + nx - 1 of row py (nx at most the width); returns how
    /// many meet the boxes, at(0 .. count - 1) in increasing column.
    int setup(const Camera& camera, int x0, int py, int nx)
    {
        camera.rowRays(x0 + 0.5, py + 0.5, nx, mCamera.data());
        for (int i = 0; i < nx; ++i) { // the camera's rays, in world and index space
            const Ray& ray = mCamera[size_t(i)];
            const Vec3d ow(ray.origin.x, ray.origin.y, ray.origin.z), dw(ray.dir.x, ray.dir.y, ray.dir.z);
            // a linear map (every map but a frustum) is applied as its matrix: no virtual calls
            mOi[size_t(i)] = mLinear ? mI0 + ow[0] * mIx + ow[1] * mIy + ow[2] * mIz : mXf.worldToIndex(ow);
            mDi[size_t(i)] = mLinear ? dw[0] * mIx + dw[1] * mIy + dw[2] * mIz : mXf.worldToIndex(ow + dw) - mOi[size_t(i)];
        }
        int nlive = 0; // the index box: each ray's anchor and span (anchorSpan)
        for (int i = 0; i < nx; ++i) {
            const size_t j = size_t(i);
            if (anchorSpan(mOi[j], mDi[j], mDt, mBox, mKa[j], mK0[j], mK1[j])) mLive[size_t(nlive++)] = i;
        }
        if (mMarchBox) { // with skipping, cut to the march box (cutSpan)
            int kept = 0;
            for (int q = 0; q < nlive; ++q) {
                const size_t j = size_t(mLive[size_t(q)]);
                if (cutSpan(mOi[j], mDi[j], mDt, *mMarchBox, mKa[j], mK0[j], mK1[j])) mLive[size_t(kept++)] = int(j);
            }
            nlive = kept;
        }
        for (int q = 0; q < nlive; ++q) {
            const size_t j = size_t(mLive[size_t(q)]);
            const Ray& ray = mCamera[j];
            mRays[size_t(q)] = RaySetup{Vec3d(ray.origin.x, ray.origin.y, ray.origin.z), Vec3d(ray.dir.x, ray.dir.y, ray.dir.z),
                                        RayLattice(mOi[j], mDi[j], mDt, mKa[j]), mK0[j], mK1[j], x0 + int(j)};
        }
        return nlive;
    }
    const RaySetup& at(int i) const { return mRays[size_t(i)]; }

private:
    const openvdb::math::Transform& mXf;
    bool mLinear;
    Vec3d mI0, mIx, mIy, mIz; ///< the linear map: index = i0 + x ix + y iy + z iz
    double mDt;
    const BBoxd& mBox;
    const BBoxd* mMarchBox;
    std::vector<RaySetup> mRays;
    std::vector<Vec3d> mOi, mDi; ///< the row's rays in index space
    std::vector<int64_t> mKa, mK0, mK1;
    std::vector<int> mLive;
    std::vector<Ray> mCamera;
};

} // namespace exshade::render::detail
