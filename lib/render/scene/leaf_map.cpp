#include "render/scene/leaf_map.h"
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <limits>

namespace exshade::render {

LeafMap::LeafMap(const openvdb::MaskTree& occupancy, const DensityBricks& bricks)
{
    std::vector<const Leaf*> leaves;
    if (!bricks.empty()) { // number as the bricks do: brick i is leaf i
        leaves.resize(bricks.count());
        for (size_t i = 0; i < bricks.count(); ++i) {
            leaves[i] = occupancy.probeConstLeaf(bricks.origin(int32_t(i)));
            if (!leaves[i]) return; // bricks of another tree: leave the map unbuilt
        }
        if (leaves.size() != occupancy.leafCount()) return;
    } else {
        for (auto it = occupancy.cbeginLeaf(); it; ++it) leaves.push_back(&*it);
    }
    if (leaves.empty() || leaves.size() > size_t(std::numeric_limits<int32_t>::max())) return;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::numeric_limits<int>::max();
        hi[a] = std::numeric_limits<int>::min();
    }
    for (const Leaf* l : leaves)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], l->origin()[a] >> 3);
            hi[a] = std::max(hi[a], l->origin()[a] >> 3);
        }
    size_t slots = 1;
    unsigned dim[3];
    for (int a = 0; a < 3; ++a) {
        dim[a] = unsigned(int64_t(hi[a]) - lo[a] + 1);
        slots *= dim[a];
        if (slots > kMaxSlots) return; // too wide a box: the walk probes the tree
    }
    mSlots.assign(slots, -1);
    for (int a = 0; a < 3; ++a) {
        mLo[a] = lo[a];
        mDim[a] = dim[a];
        mCoarseLo[a] = lo[a] >> 2; // 32^3 blocks: 4 leaves a side, absolute
        mCoarseDim[a] = unsigned((hi[a] >> 2) - mCoarseLo[a] + 1);
    }
    mCoarse.assign(size_t(mCoarseDim[0]) * mCoarseDim[1] * mCoarseDim[2], 0);
    for (size_t i = 0; i < leaves.size(); ++i) {
        const openvdb::Coord& o = leaves[i]->origin();
        const size_t x = size_t((o[0] >> 3) - mLo[0]), y = size_t((o[1] >> 3) - mLo[1]), z = size_t((o[2] >> 3) - mLo[2]);
        mSlots[(x * mDim[1] + y) * mDim[2] + z] = int32_t(i);
        const size_t cx = size_t((o[0] >> 5) - mCoarseLo[0]), cy = size_t((o[1] >> 5) - mCoarseLo[1]),
                     cz = size_t((o[2] >> 5) - mCoarseLo[2]);
        mCoarse[(cx * mCoarseDim[1] + cy) * mCoarseDim[2] + cz] = 1;
    }
    mWords.resize(leaves.size() * 8);
    for (size_t i = 0; i < leaves.size(); ++i)
        for (int w = 0; w < 8; ++w) mWords[i * 8 + size_t(w)] = leaves[i]->getValueMask().getWord<uint64_t>(openvdb::Index(w));
    if (slots <= kMaxRadiusSlots) {
        buildRadii();
        buildForward();
    }
}

void LeafMap::buildForward()
{
    // summed leaf counts: leaves in slots [0, x) x [0, y) x [0, z), at (x (dim1 + 1) + y)(dim2 + 1) + z
    const size_t sy = size_t(mDim[2]) + 1, sx = (size_t(mDim[1]) + 1) * sy;
    std::vector<int32_t> sat((size_t(mDim[0]) + 1) * sx, 0);
    for (size_t x = 1; x <= mDim[0]; ++x)
        for (size_t y = 1; y <= mDim[1]; ++y)
            for (size_t z = 1; z <= mDim[2]; ++z) {
                const int32_t here = mSlots[((x - 1) * mDim[1] + (y - 1)) * mDim[2] + (z - 1)] >= 0 ? 1 : 0;
                sat[x * sx + y * sy + z] = here + sat[(x - 1) * sx + y * sy + z] + sat[x * sx + (y - 1) * sy + z] +
                                           sat[x * sx + y * sy + z - 1] - sat[(x - 1) * sx + (y - 1) * sy + z] -
                                           sat[(x - 1) * sx + y * sy + z - 1] - sat[x * sx + (y - 1) * sy + z - 1] +
                                           sat[(x - 1) * sx + (y - 1) * sy + z - 1];
            }
    // the leaves in slots [b0, b1) of the box (b0 < b1 on every axis)
    auto leavesIn = [&](const int b0[3], const int b1[3]) {
        auto S = [&](int x, int y, int z) { return sat[size_t(x) * sx + size_t(y) * sy + size_t(z)]; };
        return S(b1[0], b1[1], b1[2]) - S(b0[0], b1[1], b1[2]) - S(b1[0], b0[1], b1[2]) - S(b1[0], b1[1], b0[2]) +
               S(b0[0], b0[1], b1[2]) + S(b0[0], b1[1], b0[2]) + S(b1[0], b0[1], b0[2]) - S(b0[0], b0[1], b0[2]);
    };
    mForward.assign(mSlots.size(), 0);
    tbb::parallel_for(tbb::blocked_range<unsigned>(0, mDim[0]), [&](const tbb::blocked_range<unsigned>& r) {
        for (unsigned x = r.begin(); x != r.end(); ++x)
            for (unsigned y = 0; y < mDim[1]; ++y)
                for (unsigned z = 0; z < mDim[2]; ++z) {
                    const size_t i = (size_t(x) * mDim[1] + y) * mDim[2] + z;
                    if (mSlots[i] >= 0) continue;
                    const int s[3] = {int(x), int(y), int(z)};
                    // the empty cube of radius r around the slot holds, in every octant, the
                    // cube of side r + 1 from it: the doubling starts at the largest power of
                    // two not above that (in wide empty space, one count per octant)
                    uint32_t lg0 = 0;
                    while ((2 << lg0) <= int(mRadius[i]) + 1 && (2 << lg0) <= kMaxForward) ++lg0;
                    uint32_t sides = 0;
                    for (int o = 0; o < 8; ++o) { // the cube doubles while it stays empty (box-clipped)
                        uint32_t lg = lg0;
                        for (int m = 2 << lg0; m <= kMaxForward; m *= 2) {
                            int b0[3], b1[3];
                            for (int a = 0; a < 3; ++a) {
                                const bool fwd = (o >> (2 - a)) & 1;
                                b0[a] = std::max(0, fwd ? s[a] : s[a] - m + 1);
                                b1[a] = std::min(int(mDim[a]), fwd ? s[a] + m : s[a] + 1);
                            }
                            if (leavesIn(b0, b1) != 0) break;
                            ++lg;
                        }
                        sides |= lg << (3 * o);
                    }
                    mForward[i] = sides;
                }
    });
}

void LeafMap::buildRadii()
{
    // r for each empty slot: the number of one-slot cube dilations of the leaves' slots it stays
    // outside (a cube dilation is one slot along x, then y, then z), up to kMaxRadius
    const size_t n = mSlots.size();
    std::vector<uint8_t> occ(n), tmp(n);
    for (size_t i = 0; i < n; ++i) occ[i] = mSlots[i] >= 0;
    mRadius.assign(n, 0);
    const size_t stride[3] = {size_t(mDim[1]) * mDim[2], mDim[2], 1};
    auto dilate = [&](const std::vector<uint8_t>& src, std::vector<uint8_t>& dst, int a) {
        for (size_t x = 0; x < mDim[0]; ++x)
            for (size_t y = 0; y < mDim[1]; ++y)
                for (size_t z = 0; z < mDim[2]; ++z) {
                    const size_t i = (x * mDim[1] + y) * mDim[2] + z;
                    const size_t c = a == 0 ? x : a == 1 ? y : z;
                    uint8_t v = src[i];
                    if (c > 0) v |= src[i - stride[a]];
                    if (c + 1 < mDim[a]) v |= src[i + stride[a]];
                    dst[i] = v;
                }
    };
    for (int r = 1; r <= kMaxRadius; ++r) {
        dilate(occ, tmp, 0);
        dilate(tmp, occ, 1);
        dilate(occ, tmp, 2);
        occ.swap(tmp);
        bool any = false;
        for (size_t i = 0; i < n; ++i)
            if (!occ[i]) {
                mRadius[i] = uint8_t(r);
                any = true;
            }
        if (!any) break;
    }
}

} // namespace exshade::render
