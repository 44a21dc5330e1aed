#include "stack/coarsen.h"
#include "common/error.h"
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/enumerable_thread_specific.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace exshade::stack {

using namespace openvdb;

int coarseFactor(double sigma, double maxSpacing, double ratio)
{
    int f = 1;
    while (f < 64 && double(2 * f) * maxSpacing <= sigma / ratio) f *= 2;
    return f;
}

math::Transform::Ptr coarseTransform(const math::Transform& fine, int factor)
{
    if (!fine.isLinear()) throw Error("coarsen: the density's transform is not linear");
    const double f = double(factor), o = 0.5 * (f - 1.0);
    // index j -> fine index f j + o -> world (OpenVDB's row-vector matrices: local, then fine)
    Mat4d local = Mat4d::identity();
    local.setToScale(Vec3d(f));
    local.setTranslation(Vec3d(o));
    const Mat4d fineMat = fine.baseMap()->getAffineMap()->getMat4();
    return math::Transform::createLinearTransform(local * fineMat);
}

int levelFactor(const math::Transform& level, const math::Transform& fine)
{
    if (level == fine) return 1;
    if (!level.isLinear() || !fine.isLinear()) return 0;
    for (int f = 2; f <= 64; f *= 2) {
        const double o = 0.5 * (f - 1.0);
        bool same = true;
        for (int c = 0; c < 4 && same; ++c) { // the origin and the three unit steps, in fine index units
            const Vec3d j(c == 1, c == 2, c == 3);
            const Vec3d a = fine.worldToIndex(level.indexToWorld(j)), b = j * double(f) + Vec3d(o);
            same = (a - b).length() <= 1e-6 * std::max(1.0, b.length());
        }
        if (same) return f;
    }
    return 0;
}

Vec3SGrid::Ptr coarsen(const Vec3SGrid::Ptr& level, int factor)
{
    if (factor == 1) return level;
    if (factor < 2 || factor > 64 || (factor & (factor - 1))) throw Error("internal: coarsen: factor " + std::to_string(factor));
    const Vec3SGrid& fine = *level;
    if (fine.tree().hasActiveTiles()) throw Error("internal: coarsen: level '" + fine.getName() + "' has active tiles");
    const double f = double(factor), o = 0.5 * (f - 1.0);
    // the active set: the 8 coarse voxels around each fine active voxel's coarse position. A fine
    // leaf's voxels fall on few coarse voxels (at most 5^3 at factor 2): each is marked once in a
    // local box first, then set with its 7 neighbours above.
    MaskGrid mask;
    {
        tbb::enumerable_thread_specific<MaskTree> parts(MaskTree(false));
        tree::LeafManager<const Vec3STree> leaves(fine.tree());
        leaves.foreach([&](const Vec3STree::LeafNodeType& leaf, size_t) {
            auto acc = tree::ValueAccessor<MaskTree>(parts.local());
            const int L = int(Vec3STree::LeafNodeType::DIM);
            const auto floorOf = [&](const Coord& ijk) {
                const Vec3d q = coarseIndexOf(ijk, factor);
                return Coord(int(std::floor(q[0])), int(std::floor(q[1])), int(std::floor(q[2])));
            };
            const Coord b0 = floorOf(leaf.origin()), b1 = floorOf(leaf.origin().offsetBy(L - 1));
            const Coord dim = b1 - b0 + Coord(1);
            std::array<bool, 5 * 5 * 5> seen{};
            for (auto it = leaf.cbeginValueOn(); it; ++it) {
                const Coord c = floorOf(it.getCoord()) - b0;
                seen[size_t((c[0] * dim[1] + c[1]) * dim[2] + c[2])] = true;
            }
            for (int x = 0; x < dim[0]; ++x)
                for (int y = 0; y < dim[1]; ++y)
                    for (int z = 0; z < dim[2]; ++z) {
                        if (!seen[size_t((x * dim[1] + y) * dim[2] + z)]) continue;
                        const Coord c0 = b0.offsetBy(x, y, z);
                        for (int k = 0; k < 8; ++k) acc.setValueOn(c0.offsetBy(k & 1, (k >> 1) & 1, (k >> 2) & 1));
                    }
        });
        for (auto& p : parts) mask.tree().topologyUnion(p);
    }
    auto out = Vec3SGrid::create(Vec3s(0.0f));
    out->setTransform(coarseTransform(fine.transform(), factor));
    out->setName(fine.getName());
    out->setGridClass(fine.getGridClass());
    out->setVectorType(fine.getVectorType());
    out->tree().topologyUnion(mask.tree());
    out->tree().voxelizeActiveTiles();
    // each coarse voxel: the tent-weighted mean of the fine active voxels within `factor` of its
    // centre, renormalized. The tent is trilinear interpolation's adjoint, so it is summed from the
    // fine side: each fine voxel adds itself, times its trilinear weight, to the 8 coarse voxels
    // around its coarse position -- 8 terms a fine voxel, whatever the factor (the sum over a
    // coarse voxel's (2 factor)^3 fine neighbours costs 64x that at factor 8). A coarse leaf
    // gathers from the fine leaves its voxels' supports touch.
    const int L = int(Vec3STree::LeafNodeType::DIM);
    tree::LeafManager<Vec3STree> leaves(out->tree());
    leaves.foreach([&](Vec3STree::LeafNodeType& leaf, size_t) {
        auto acc = fine.getConstAccessor();
        std::array<Vec3d, Vec3STree::LeafNodeType::SIZE> sum;
        sum.fill(Vec3d(0.0));
        const Coord J0 = leaf.origin();
        // the fine voxels within `factor` of the leaf's coarse centres: fine index f J + o +- (f - 1)
        Coord lo, hi;
        for (int a = 0; a < 3; ++a) {
            lo[a] = int(std::floor(f * J0[a] + o - f)) + 1;
            hi[a] = int(std::ceil(f * (J0[a] + L - 1) + o + f)) - 1;
        }
        const auto leafFloor = [L](int v) { return v & ~(L - 1); };
        for (int x = leafFloor(lo[0]); x <= hi[0]; x += L)
            for (int y = leafFloor(lo[1]); y <= hi[1]; y += L)
                for (int z = leafFloor(lo[2]); z <= hi[2]; z += L) {
                    const auto* src = acc.probeConstLeaf(Coord(x, y, z));
                    if (!src) continue;
                    for (auto it = src->cbeginValueOn(); it; ++it) {
                        const Coord ijk = it.getCoord();
                        if (ijk[0] < lo[0] || ijk[0] > hi[0] || ijk[1] < lo[1] || ijk[1] > hi[1] || ijk[2] < lo[2] || ijk[2] > hi[2])
                            continue;
                        const Vec3d q = coarseIndexOf(ijk, factor);
                        const Coord c0(int(std::floor(q[0])), int(std::floor(q[1])), int(std::floor(q[2])));
                        const Vec3d t = q - c0.asVec3d();
                        const Vec3d v(*it);
                        for (int k = 0; k < 8; ++k) {
                            const Coord c = c0.offsetBy(k & 1, (k >> 1) & 1, (k >> 2) & 1) - J0;
                            if (c[0] < 0 || c[0] >= L || c[1] < 0 || c[1] >= L || c[2] < 0 || c[2] >= L) continue;
                            const double w = ((k & 1) ? t[0] : 1.0 - t[0]) * ((k & 2) ? t[1] : 1.0 - t[1]) *
                                             ((k & 4) ? t[2] : 1.0 - t[2]);
                            sum[Vec3STree::LeafNodeType::coordToOffset(c + J0)] += w * v;
                        }
                    }
                }
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const Vec3d& s = sum[it.pos()];
            const double len = s.length();
            it.setValue(len > 0.0 ? Vec3s(s / len) : Vec3s(0.0f));
        }
    });
    for (auto it = fine.beginMeta(); it != fine.endMeta(); ++it) out->insertMeta(it->first, *it->second);
    return out;
}

Vec3SGrid::Ptr coarsenWithin(const Vec3SGrid::Ptr& level, int maxFactor, double boundDegrees)
{
    for (int f = maxFactor; f >= 2; f /= 2) {
        auto c = coarsen(level, f);
        const double mean = coarseningError(*level, *c, f, false).mean;
        if (mean <= boundDegrees) return c;
        // halving the factor at most about quarters the error (a smooth field's error goes as
        // f^2; Colin27's, the CT head's, dominated by folds and noise, nearly as f): over four
        // times the bound, no finer factor meets it either
        if (mean > 4.0 * boundDegrees) break;
    }
    return level;
}

CoarseningError coarseningError(const Vec3SGrid& fine, const Vec3SGrid& coarse, int factor, bool percentile)
{
    struct Part {
        std::vector<float> angles;
        double sum = 0.0;
        size_t count = 0;
    };
    tbb::enumerable_thread_specific<Part> parts;
    tree::LeafManager<const Vec3STree> leaves(fine.tree());
    leaves.foreach([&](const Vec3STree::LeafNodeType& leaf, size_t) {
        auto acc = coarse.getConstAccessor();
        auto& out = parts.local();
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            const Vec3s a = *it;
            const Vec3s b = tools::BoxSampler::sample(acc, coarseIndexOf(it.getCoord(), factor));
            const double la = a.length(), lb = b.length();
            if (!(la > 0.0 && lb > 0.0)) continue;
            const float angle = float(std::acos(std::clamp(double(a.dot(b)) / (la * lb), -1.0, 1.0)) * 180.0 / M_PI);
            out.sum += double(angle);
            ++out.count;
            if (percentile) out.angles.push_back(angle);
        }
    });
    CoarseningError e;
    double sum = 0.0;
    size_t count = 0;
    for (const auto& p : parts) sum += p.sum, count += p.count;
    if (count == 0) return e;
    e.mean = sum / double(count);
    if (!percentile) return e;
    std::vector<float> all;
    all.reserve(count);
    for (auto& p : parts) all.insert(all.end(), p.angles.begin(), p.angles.end()), std::vector<float>().swap(p.angles);
    const size_t k = std::min(all.size() - 1, size_t(std::ceil(0.99 * double(all.size()))) - 1); // nearest rank
    std::nth_element(all.begin(), all.begin() + std::ptrdiff_t(k), all.end());
    e.p99 = all[k];
    return e;
}

} // namespace exshade::stack
