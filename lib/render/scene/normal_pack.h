// exshade/render/scene/normal_pack.h — the normal levels of a stack interleaved per voxel.
// Contract: for exaggerated shading, which reads every level at every shaded sample, the levels
// in use are packed into one index tree (the first packed level's topology; -1 where there is no
// normal) and one record of `levels` Vec3s per active voxel, numbered in leaf order, so a sample
// reads 8 indices and 8 contiguous records instead of 8 voxels from each level's tree; lit and
// toon pack their one level the same way (firstLevel says which). A voxel that a later level does
// not hold reads that level's value there (its background outside its tree); a voxel outside the
// first level's active set has no record and reads as zero, which is what prep's stacks store
// there (a hand-made stack whose first level holds other inactive values is shaded as if they
// were zero). Built once per
// Scene, in parallel over leaves (the same records for any thread count); read-only afterwards.
#pragma once
#include "render/scene/density_bricks.h"
#include "render/march/sampler.h"
#include <openvdb/openvdb.h>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

namespace exshade::render {

struct NormalPack {
    openvdb::Int32Grid::Ptr index;
    /// `levels` records per indexed voxel, then the zero record (number `voxels`: `levels` zero
    /// Vec3s) and 2 zero Vec3s of padding
    std::unique_ptr<openvdb::Vec3s[]> records;
    size_t voxels = 0;                         ///< indexed voxels
    int levels = 0;
    int firstLevel = 0; ///< the stack level of each record's first entry (the rest follow in order)
    /// For brick i of the scene's DensityBricks, the 9^3 record indices its cells read (-1: no
    /// record), at i * DensityBricks::kSize: a sample in a brick's leaf needs no tree access.
    std::unique_ptr<int32_t[]> brickIndices;
    size_t bricks = 0;
};

/// Packs levels[0 .. count) (count <= levels.size(), >= 1) on the active voxels of `topology`
/// (the stack's level 0, on the density's grid); a level on a coarser grid (stack/coarsen.h) is
/// interpolated (trilinear) at each voxel. firstLevel is recorded as given (the stack level that
/// levels[0] is).
NormalPack buildNormalPack(const openvdb::Vec3SGrid& topology, const std::vector<openvdb::Vec3SGrid::Ptr>& levels,
                           int count, int firstLevel = 0);

/// Fills pack.brickIndices for every brick of `bricks` (built for the same density's occupancy).
void attachBricks(NormalPack& pack, const DensityBricks& bricks);

/// Trilinear reconstruction of the first L levels of a NormalPack at index-space p (L a
/// compile-time count, so the loops unroll; L <= pack.levels). out[i] receives level i (not
/// normalized); corners without a record contribute zero. `brick` (with its leaf's `origin`)
/// names the DensityBricks brick whose leaf the sample's cell is likely in, or -1.
class PackedTrilinear {
    typedef float F4 __attribute__((vector_size(16))); // GCC's and clang's vector extension

public:
    explicit PackedTrilinear(const NormalPack& pack) : mPack(pack), mAcc(pack.index->tree()) {}

    template<int L>
    EXSHADE_ALWAYS_INLINE void levels(float x, float y, float z, openvdb::Vec3s* out, int32_t brick = -1,
                                      const openvdb::Coord& origin = openvdb::Coord())
    {
        const openvdb::Coord ijk = cellOf(x, y, z);
        levels<L>(ijk, x - float(ijk[0]), y - float(ijk[1]), z - float(ijk[2]), out, brick, origin);
    }
    /// The same, for the sample in cell ijk at fractions (u, v, w) in [0, 1).
    /// `offset`, when >= 0, is the cell's offset in the brick (DensityBricks::offset(origin,
    /// ijk), the cell known to lie in the brick's leaf); -1: checked here.
    template<int L>
    EXSHADE_ALWAYS_INLINE void levels(const openvdb::Coord& ijk, float u, float v, float w, openvdb::Vec3s* out,
                                      int32_t brick = -1, const openvdb::Coord& origin = openvdb::Coord(),
                                      int offset = -1)
    {
        static_assert(L >= 1 && L <= 8, "1 to 8 levels");
        // L <= mPack.levels (the callers check): a record's last vector then ends at most 3
        // floats past it, inside the next record or the array's padding
        if (ijk != mCell) { // consecutive samples in one cell reuse its 8 records
            int32_t idx[8];
            const int off = brick >= 0 && size_t(brick) < mPack.bricks ? DensityBricks::offset(origin, ijk, offset) : -1;
            if (off >= 0) { // in the brick's leaf: its block holds the 8 indices
                const int32_t* b = mPack.brickIndices.get() + size_t(brick) * DensityBricks::kSize + off;
                for (int k = 0; k < 8; ++k) idx[k] = b[DensityBricks::kCorner[k]];
            } else {
                fetchCell(mAcc, ijk, idx);
            }
            // a corner without a record reads the zero record: no branch per corner and sample
            const size_t stride = size_t(mPack.levels);
            for (int k = 0; k < 8; ++k)
                mRec[k] = &mPack.records[(idx[k] < 0 ? mPack.voxels : size_t(idx[k])) * stride][0];
            mCell = ijk;
        }
        const float wx[2] = {1.0f - u, u}, wy[2] = {1.0f - v, v}, wz[2] = {1.0f - w, w};
        // the record's 3L floats as whole 4-float vectors (the array is padded for the last one's
        // tail); each lane takes the same multiplies and adds, in the same order, as a scalar loop
        constexpr int NV = (3 * L + 3) / 4;
        F4 acc[NV] = {};
        for (int k = 0; k < 8; ++k) {
            const float wt = wx[(k >> 2) & 1] * wy[(k >> 1) & 1] * wz[k & 1];
            const float* r = mRec[k];
            for (int j = 0; j < NV; ++j) {
                F4 rv;
                std::memcpy(&rv, r + 4 * j, sizeof rv);
                acc[j] += wt * rv;
            }
        }
        float o[4 * NV];
        std::memcpy(o, acc, sizeof o);
        for (int l = 0; l < L; ++l) out[l] = openvdb::Vec3s(o[3 * l], o[3 * l + 1], o[3 * l + 2]);
    }

private:
    const NormalPack& mPack;
    openvdb::tree::ValueAccessor<const openvdb::Int32Tree> mAcc;
    openvdb::Coord mCell{INT32_MIN, INT32_MIN, INT32_MIN};
    const float* mRec[8]; ///< the current cell's 8 records (the zero record where a corner has none)
};

} // namespace exshade::render
