// exshade/render/march/walk.h — one ray's walk over its sample lattice through the occupancy tree.
// Contract: a ray's fixed-point sample lattice (march/lattice.h), k in [k0, k1]: one lattice
// per ray, anchored by the marcher the same way with skipping or without, so skipping changes the
// work and never the image. visit() hands its visitor, in increasing order, exactly the k whose
// cell (the lattice point's, LatticePoint::cell) is active in the occupancy tree (scene/occupancy.h):
// every non-empty cell the ray samples is visited, no empty one is. In the style of NanoVDB's
// HDDA it walks the tree incrementally: inside the current leaf a sample costs a few integer adds
// and one bit test (the leaf is kept, not looked up again); a sample that leaves it probes the
// tree once, and when it lands in a missing node of any level (8^3, 128^3, 4096^3) the walk jumps
// to the last lattice point inside that node in one step (estimated in double, then checked on
// the lattice itself, so no point outside the node is ever skipped). The tree must hold no
// active tiles (buildOccupancy guarantees it). With a LeafMap of the same tree (and bricks),
// entering a leaf reads the map instead of the tree, and a missing leaf is jumped as the largest
// cube of empty leaf slots around it (LeafMap::emptyRadius) or ahead of it (LeafMap::forwardCube,
// when the ray crosses more of that one), or as its 32^3 block (or the tree's
// larger missing node) when that cube is small and the map's coarse level has no leaf there: the
// same samples, fewer instructions. A visited sample's density is read from its leaf's block
// (march/block_source.h: a brick or a gathered block), so the sample loop makes no tree call.
// DenseWalk (march/dense_walk.h) has the same interface and visits every lattice point: the
// integrator is one loop over either. One walker per thread (it owns an accessor); begin()
// starts a ray.
#pragma once
#include "render/march/block_source.h"
#include "render/march/lattice.h"
#include "render/march/sample_site.h"
#include "render/scene/density_bricks.h"
#include "render/scene/leaf_map.h"
#include <openvdb/openvdb.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace exshade::render {

class LatticeWalk {
public:
    /// The current leaf's block comes from `bricks` (built for this occupancy) or, without them,
    /// is gathered from `density` (BlockSource). With `map` (built from this occupancy and these
    /// bricks, not empty), leaves are found through it.
    explicit LatticeWalk(const openvdb::MaskTree& occupancy, const DensityBricks* bricks = nullptr,
                         const LeafMap* map = nullptr, const openvdb::FloatTree* density = nullptr)
        : mAcc(occupancy), mMap(map && !map->empty() ? map : nullptr), mBlocks(bricks, occupancy.leafCount(), density)
    {
    }

    /// Starts a ray: its lattice (kept by reference: it must outlive the walk) and [k0, k1].
    void begin(const RayLattice& lattice, int64_t k0, int64_t k1)
    {
        mLat = &lattice;
        const openvdb::Vec3d& dir = lattice.dir();
        for (int a = 0; a < 3; ++a) mInv[a] = dir[a] != 0.0 ? 1.0 / dir[a] : 0.0;
        mInvDt = 1.0 / lattice.dt();
        bool forward[3];
        for (int a = 0; a < 3; ++a) forward[a] = dir[a] >= 0.0;
        mOctant = LeafMap::octant(forward);
        mK = k0;
        mK1 = k1;
        lattice.at(k0, mP);
        for (int a = 0; a < 3; ++a) mS[a] = lattice.stepFixed()[a];
        // the last ray's leaf stays current: the first sample checks that it holds the point
        if (mWords) setLocal();
    }

    /// Calls fn(k, p, offset) for each lattice index k of the span whose cell is active, in
    /// increasing order, with its point p and its cell's offset in its leaf's 9^3 block
    /// (DensityBricks::offset), until fn returns true (the ray is done: its early termination)
    /// or the span ends. Inline, and the scan of a leaf runs in locals
    /// (registers) with the visitor inlined into it: in the current leaf a sample costs a few
    /// register adds, a compare and a bit test (the point is kept relative to the leaf, so "still
    /// in the leaf" is one unsigned compare and the cell's mask word is the local x); entering the
    /// next leaf is inline too, its jumps out of line. density() and site() are the visited
    /// sample's, inside fn.
    /// RareExits: the leaf's exit marked unlikely, which lets the compiler keep a light visitor's
    /// sums in registers (the unshaded frame measured 0.96x with it); a shading visitor's frame
    /// measured slower with it (exaggerated 1.1x), lit the same.
    template<bool RareExits = false, class Visit>
    EXSHADE_ALWAYS_INLINE void visit(Visit&& fn)
    {
        for (;;) {
            if (mWords) {
                const uint64_t* const words = mWords;
                const int64_t K1 = mK1;
                const RayLattice::Fixed SX = mS[0], SY = mS[1], SZ = mS[2];
                const openvdb::Coord origin = mLeafOrigin;
                int64_t K = mK;
                RayLattice::Fixed X = mL[0], Y = mL[1], Z = mL[2];
                bool stop = false;
                while (K <= K1) {
                    // in the leaf: every local coordinate in [0, 8) voxels (a negative one sets the top bits)
                    const bool leaves = uint64_t(X | Y | Z) >= kLeafSpan;
                    if (RareExits ? __builtin_expect(leaves, 0) : leaves) break;
                    const int x = RayLattice::cellOf(X), y = RayLattice::cellOf(Y), z = RayLattice::cellOf(Z);
                    // bit (x << 6 | y << 3 | z): bit (y << 3 | z) of word x
                    if ((words[x] >> ((y << 3) | z)) & 1u) {
                        LatticePoint p;
                        p.cell = openvdb::Coord(origin[0] + x, origin[1] + y, origin[2] + z);
                        p.u = RayLattice::fraction(X);
                        p.v = RayLattice::fraction(Y);
                        p.w = RayLattice::fraction(Z);
                        // the cell's offset in the leaf's density brick (DensityBricks::offset)
                        const int offset = (x * DensityBricks::kSide + y) * DensityBricks::kSide + z;
                        if (fn(K, static_cast<const LatticePoint&>(p), offset)) {
                            stop = true;
                            break;
                        }
                    }
                    ++K; // the next sample
                    X += SX;
                    Y += SY;
                    Z += SZ;
                }
                if (stop) { // the leaf stays current; begin() places the next ray's point in it (a
                    // visit() without begin() would go on after the sample it stopped at)
                    mK = K + 1;
                    mL[0] = X + SX;
                    mL[1] = Y + SY;
                    mL[2] = Z + SZ;
                    return;
                }
                mK = K;
                if (K > K1) return;
                // left the leaf: the point back in absolute fixed point
                mP[0] = X + mO[0];
                mP[1] = Y + mO[1];
                mP[2] = Z + mO[2];
                mWords = nullptr;
            }
            if (mK > mK1) return;
            enterLeaf(openvdb::Coord(RayLattice::cellOf(mP[0]), RayLattice::cellOf(mP[1]), RayLattice::cellOf(mP[2])));
        }
    }

    uint64_t jumps() const { return mJumps; }
    /// The density of the sample being visited at p, its cell at `offset` in the leaf's block
    /// (the walk needs a block source: bricks or a density).
    EXSHADE_ALWAYS_INLINE float density(const LatticePoint& p, int offset) const
    {
        return DensityBricks::sampleAt(mBlocks.block(), offset, p.u, p.v, p.w);
    }
    /// Where the sample being visited lies: its leaf's brick, origin and its cell's offset.
    SampleSite site(int offset) const { return SampleSite{mBlocks.number(), mLeafOrigin, offset}; }
    /// The 9^3 density block of the leaf of the sample being visited (null without a source).
    const float* brick() const { return mBlocks.block(); }
    int32_t brickNumber() const { return mBlocks.number(); }
    const openvdb::Coord& leafOrigin() const { return mLeafOrigin; }

private:
    /// The sample at mK (cell ijk) left the current leaf: probe the tree at its cell; in a
    /// missing node, jump across it (mK moves past the node's last lattice point), else make its
    /// leaf current. Inline in visit(): against a call, it measured 0.96x for the unshaded frame
    /// and 0.98x for the shaded ones (A/B medians, VTK's ground).
    EXSHADE_ALWAYS_INLINE void enterLeaf(const openvdb::Coord& ijk)
    {
        if (mMap) {
            const int32_t i = mMap->slot(ijk);
            if (i >= 0) {
                makeCurrent(mMap->words(i), openvdb::Coord(ijk[0] & ~7, ijk[1] & ~7, ijk[2] & ~7));
                mBlocks.enter(i, mLeafOrigin); // the map numbers leaves as the bricks do
                return;
            }
            // the empty cube of slots around this one (its radius r slots), unless r < 2 and the
            // 32^3 block is empty: that block may lie in a larger missing node (wide, sparse
            // scenes), so ask the tree then
            const int r = mMap->emptyRadius(ijk);
            if (r < 2 && mMap->coarseEmpty(ijk)) {
                jumpNode(ijk, std::max(32, treeNodeSide(ijk)));
                return;
            }
            // the empty cube ahead of the ray from this slot, when the ray crosses more of it than
            // of the centred cube (about n slots against about r + 1/2)
            openvdb::Coord ahead;
            const int n = mMap->forwardCube(ijk, mOctant, ahead);
            if (n > r + 1) {
                jumpBox(openvdb::Coord(ahead[0] * 8, ahead[1] * 8, ahead[2] * 8), n * 8);
            } else {
                const openvdb::Coord lo(((ijk[0] >> 3) - r) * 8, ((ijk[1] >> 3) - r) * 8, ((ijk[2] >> 3) - r) * 8);
                jumpBox(lo, (2 * r + 1) * 8);
            }
            return;
        }
        if (const auto* leaf = mAcc.probeConstLeaf(ijk)) {
            makeCurrent(leaf);
            mBlocks.enter(mLeafOrigin);
            return;
        }
        jumpNode(ijk, treeNodeSide(ijk)); // a missing node (the tree holds no active tiles)
    }

    /// Makes `leaf` (which holds the point at mK) current: its mask words, its origin, and the
    /// point relative to it.
    void makeCurrent(const openvdb::MaskTree::LeafNodeType* leaf)
    {
        // the mask's array of 8 words (word x holds the cells of local x), through the one
        // accessor that returns a word by reference: it is non-const, and nothing is written
        makeCurrent(&const_cast<LeafMask&>(leaf->getValueMask()).getWord<openvdb::Index64>(0), leaf->origin());
    }
    /// The same for the leaf at `origin` whose mask words are `words` (LeafMap::words).
    void makeCurrent(const uint64_t* words, const openvdb::Coord& origin)
    {
        mWords = words;
        mLeafOrigin = origin;
        // (a multiply, not a shift: origins can be negative)
        for (int a = 0; a < 3; ++a) mO[a] = RayLattice::Fixed(mLeafOrigin[a]) * (RayLattice::Fixed(1) << RayLattice::kFracBits);
        setLocal();
    }
    void setLocal()
    {
        for (int a = 0; a < 3; ++a) mL[a] = mP[a] - mO[a];
    }

    /// The side of the tree's deepest node holding ijk (8 for a missing leaf in a present node).
    int treeNodeSide(const openvdb::Coord& ijk)
    {
        static constexpr int kDims[5] = {4096, 4096, 128, 8, 1}; // by getValueDepth + 1
        return kDims[mAcc.getValueDepth(ijk) + 1];
    }

    /// Moves mK past the last lattice point inside the empty, D-aligned cube holding ijk (the
    /// cell of the point at mK), and mP to the point at the new mK (the first past that one).
    EXSHADE_NOINLINE void jumpNode(const openvdb::Coord& ijk, int D) { jumpBox(ijk & ~(D - 1), D); }

    /// The same for the empty cube of side D at lo, which holds the cell of the point at mK.
    EXSHADE_NOINLINE void jumpBox(const openvdb::Coord& lo, int D)
    {
        const openvdb::Vec3d& o = mLat->origin();
        const openvdb::Vec3d& d = mLat->dir();
        double te = INFINITY; // where the ray leaves the empty node
        for (int a = 0; a < 3; ++a) {
            const double c0 = double(lo[a]);
            if (d[a] > 0) te = std::min(te, (c0 + D - o[a]) * mInv[a]);
            else if (d[a] < 0) te = std::min(te, (c0 - o[a]) * mInv[a]);
        }
        // the last lattice point inside the node, estimated in double, then checked on the
        // lattice: the points from mK to it lie on one segment inside the (convex) node
        const double q = te * mInvDt - 0.01;
        int64_t kk = int64_t(q); // floor, inline
        if (double(kk) > q) --kk;
        kk = std::clamp(kk, mK, std::max(mK, mK1));
        RayLattice::Fixed P[3] = {mP[0], mP[1], mP[2]}; // the point at kk (at mK: in the node)
        if (kk > mK) {
            mLat->at(kk, P);
            for (;;) { // back along the lattice (exact integer steps) until the point is in the node
                bool inside = true;
                for (int a = 0; a < 3; ++a)
                    inside = inside && unsigned(RayLattice::cellOf(P[a])) - unsigned(lo[a]) < unsigned(D);
                if (inside || --kk == mK) break;
                for (int a = 0; a < 3; ++a) P[a] -= mS[a];
            }
            if (kk == mK)
                for (int a = 0; a < 3; ++a) P[a] = mP[a];
        }
        mK = kk + 1; // the point at kk (or at mK, when nothing lay further) is in the empty node
        for (int a = 0; a < 3; ++a) mP[a] = P[a] + mS[a];
        ++mJumps;
    }

    openvdb::tree::ValueAccessor<const openvdb::MaskTree> mAcc;
    const LeafMap* mMap;
    using LeafMask = openvdb::MaskTree::LeafNodeType::NodeMaskType;
    static_assert(LeafMask::WORD_COUNT == 8, "a leaf's mask is 8 words of 64 bits, one per local x");
    /// the local coordinates' bound: 8 voxels in fixed point
    static constexpr uint64_t kLeafSpan = uint64_t(8) << RayLattice::kFracBits;
    const uint64_t* mWords = nullptr; ///< the current leaf's 8 mask words (null: no leaf is current)
    openvdb::Coord mLeafOrigin;
    RayLattice::Fixed mO[3] = {0, 0, 0}; ///< the current leaf's origin in fixed point
    RayLattice::Fixed mL[3] = {0, 0, 0}; ///< with a current leaf, the point at mK relative to mO (mP is then stale)
    const RayLattice* mLat = nullptr;
    openvdb::Vec3d mInv;
    double mInvDt = 1.0;
    int mOctant = 7; ///< LeafMap::octant of the ray's direction (per axis: >= 0)
    RayLattice::Fixed mP[3] = {0, 0, 0}; ///< the point at mK (without a current leaf)
    RayLattice::Fixed mS[3] = {0, 0, 0}; ///< the lattice's step
    int64_t mK = 0, mK1 = -1;
    uint64_t mJumps = 0;
    BlockSource mBlocks; ///< last: its gather accessor and cache are cold
};

} // namespace exshade::render
