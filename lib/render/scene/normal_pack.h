// exshade/render/scene/normal_pack.h — the normal levels of a stack interleaved per voxel.
// Contract: for exaggerated shading, which reads every level at every shaded sample, the levels
// in use are packed into one index tree (the first packed level's topology; -1 where there is no
// normal) and one record of `levels` normals per active voxel, numbered in leaf order, so a sample
// reads 8 indices and 8 contiguous records instead of 8 voxels from each level's tree; lit and
// toon pack their one level the same way (firstLevel says which). A record holds each component
// as a half float (6 bytes a level instead of 12), rounded to nearest: a stack's normal levels are
// half on disk, so their values are held exactly (a coarse level's interpolated values and a
// --full-resolution stack's floats by at most 2^-11 of a component); a vector longer than about
// 1.005 (a hand-made stack's) is shortened to unit length, and a non-finite one is refused. A voxel that a later level does
// not hold reads that level's value there (its background outside its tree); a voxel outside the
// first level's active set has no record and reads as zero, which is what prep's stacks store
// there (a hand-made stack whose first level holds other inactive values is shaded as if they
// were zero). Built once per
// Scene, in parallel over leaves (the same records for any thread count); read-only afterwards.
#pragma once
#include "render/scene/density_bricks.h"
#include "render/march/sampler.h"
#include "common/lanes.h"
#include <openvdb/openvdb.h>
#include <cstddef>
#include <cstdint>
#include <cstring>
#if defined(__F16C__)
#include <immintrin.h>
#endif
#include <memory>
#include <vector>

namespace exshade::render {

struct NormalPack {
    openvdb::Int32Grid::Ptr index;
    /// `levels` normals (3 half floats' bits each) per indexed voxel, then the zero record
    /// (number `voxels`: 3 * `levels` zero halves) and kPadding zero halves
    std::unique_ptr<uint16_t[]> records;
    static constexpr int kPadding = 4; ///< halves past the zero record (4-half loads)
    size_t voxels = 0;                         ///< indexed voxels
    int levels = 0;
    int firstLevel = 0; ///< the stack level of each record's first entry (the rest follow in order)
    /// For brick i of the scene's DensityBricks, the 9^3 record indices its cells read (-1: no
    /// record), at i * DensityBricks::kSize: a sample in a brick's leaf needs no tree access.
    std::unique_ptr<int32_t[]> brickIndices;
    size_t bricks = 0;
};

/// The bits of the half float nearest c (ties to even): what a record holds for a component c.
uint16_t halfBits(float c);

/// 4 consecutive half floats' bits as floats, for finite halves, by integer operations: a half's
/// exponent and mantissa moved to a float's places and the exponent bias changed by a multiply
/// by 2^112 (exact; a subnormal half becomes the normal float of its value), then its sign.
EXSHADE_ALWAYS_INLINE lanes::F4 widenHalvesPortable(const uint16_t* h)
{
    typedef uint32_t U4 __attribute__((vector_size(16)));
    const U4 b = {h[0], h[1], h[2], h[3]};
    const U4 magnitude = (b & 0x7fffu) << 13, sign = (b & 0x8000u) << 16;
    lanes::F4 f;
    std::memcpy(&f, &magnitude, sizeof f);
    f *= 0x1p112f;
    U4 bits;
    std::memcpy(&bits, &f, sizeof bits);
    bits |= sign;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

/// 4 consecutive half floats' bits as floats, for finite halves (a pack holds no other): with
/// F16C one instruction, else integer operations with the same results.
EXSHADE_ALWAYS_INLINE lanes::F4 widenHalves(const uint16_t* h)
{
#if defined(__F16C__)
    return lanes::F4(_mm_cvtph_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(h))));
#else
    return widenHalvesPortable(h);
#endif
}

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
/// normalized): the trilinear blend of the widened halves; corners without a record contribute zero. `brick` (with its leaf's `origin`)
/// names the DensityBricks brick whose leaf the sample's cell is likely in, or -1.
class PackedTrilinear {
    using F4 = lanes::F4;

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
        // L <= mPack.levels (the callers check): a record's last 4 halves then end at most 3
        // halves past it, inside the next record or the array's padding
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
            const size_t stride = 3 * size_t(mPack.levels);
            for (int k = 0; k < 8; ++k)
                mRec[k] = mPack.records.get() + (idx[k] < 0 ? mPack.voxels : size_t(idx[k])) * stride;
            mCell = ijk;
        }
        const float wx[2] = {1.0f - u, u}, wy[2] = {1.0f - v, v}, wz[2] = {1.0f - w, w};
        // the record's 3L halves as whole 4-half vectors (the array is padded for the last one's
        // tail), widened; each lane takes the same multiplies and adds, in the same order, as a
        // scalar loop
        constexpr int NV = (3 * L + 3) / 4;
        F4 acc[NV] = {};
        for (int k = 0; k < 8; ++k) {
            const float wt = wx[(k >> 2) & 1] * wy[(k >> 1) & 1] * wz[k & 1];
            for (int j = 0; j < NV; ++j) acc[j] += wt * widenHalves(mRec[k] + 4 * j);
        }
        float o[4 * NV];
        std::memcpy(o, acc, sizeof o);
        for (int l = 0; l < L; ++l) out[l] = openvdb::Vec3s(o[3 * l], o[3 * l + 1], o[3 * l + 2]);
    }

private:
    const NormalPack& mPack;
    openvdb::tree::ValueAccessor<const openvdb::Int32Tree> mAcc;
    openvdb::Coord mCell{INT32_MIN, INT32_MIN, INT32_MIN};
    const uint16_t* mRec[8]; ///< the current cell's 8 records (the zero record where a corner has none)
};

} // namespace exshade::render
