// exshade/render/normal_pack.h — the normal levels of a stack interleaved per voxel.
// Contract: for exaggerated shading, which reads every level at every shaded sample, the levels
// in use are packed into one index tree (level 0's topology; -1 where there is no normal) and one
// record of `levels` Vec3s per active voxel, numbered in leaf order, so a sample reads 8 indices
// and 8 contiguous records instead of 8 voxels from each level's tree. A voxel that a level does
// not hold reads that level's value there (its background outside its tree). Built once per
// Scene, in parallel over leaves (the same records for any thread count); read-only afterwards.
#pragma once
#include "render/sampler.h"
#include <openvdb/openvdb.h>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace exshade::render {

struct NormalPack {
    openvdb::Int32Grid::Ptr index;
    std::unique_ptr<openvdb::Vec3s[]> records; ///< `levels` records per indexed voxel
    size_t voxels = 0;                         ///< indexed voxels
    int levels = 0;
};

/// Packs levels[0 .. count) (count <= levels.size(), >= 1).
NormalPack buildNormalPack(const std::vector<openvdb::Vec3SGrid::Ptr>& levels, int count);

/// Trilinear reconstruction of every level of a NormalPack at index-space p. out[i] receives
/// level i (not normalized); corners without a record contribute zero.
class PackedTrilinear {
public:
    explicit PackedTrilinear(const NormalPack& pack) : mPack(pack), mAcc(pack.index->tree()) {}

    void operator()(float x, float y, float z, openvdb::Vec3s* out)
    {
        int32_t idx[8];
        const openvdb::Vec3f f = fetchCell(mAcc, x, y, z, idx);
        const float u = f[0], v = f[1], w = f[2];
        const float wx[2] = {1.0f - u, u}, wy[2] = {1.0f - v, v}, wz[2] = {1.0f - w, w};
        const int L = mPack.levels;
        for (int l = 0; l < L; ++l) out[l] = openvdb::Vec3s(0.0f);
        for (int k = 0; k < 8; ++k) {
            if (idx[k] < 0) continue;
            const float wt = wx[(k >> 2) & 1] * wy[(k >> 1) & 1] * wz[k & 1];
            const openvdb::Vec3s* r = mPack.records.get() + size_t(idx[k]) * L;
            for (int l = 0; l < L; ++l) out[l] += wt * r[l];
        }
    }

private:
    const NormalPack& mPack;
    openvdb::tree::ValueAccessor<const openvdb::Int32Tree> mAcc;
};

} // namespace exshade::render
