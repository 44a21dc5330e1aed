#include "stack/coarsen.h"
#include "common/error.h"
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/enumerable_thread_specific.h>
#include <algorithm>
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
    const double f = double(factor), o = 0.5 * (f - 1.0);
    // the active set: the 8 coarse voxels around each fine active voxel's coarse position
    MaskGrid mask;
    {
        tbb::enumerable_thread_specific<MaskTree> parts(MaskTree(false));
        tree::LeafManager<const Vec3STree> leaves(fine.tree());
        leaves.foreach([&](const Vec3STree::LeafNodeType& leaf, size_t) {
            auto acc = tree::ValueAccessor<MaskTree>(parts.local());
            for (auto it = leaf.cbeginValueOn(); it; ++it) {
                const Coord ijk = it.getCoord();
                const Vec3d q = coarseIndexOf(ijk, factor);
                const Coord c0(int(std::floor(q[0])), int(std::floor(q[1])), int(std::floor(q[2])));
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
    // centre, renormalized
    tree::LeafManager<Vec3STree> leaves(out->tree());
    leaves.foreach([&](Vec3STree::LeafNodeType& leaf, size_t) {
        auto acc = fine.getConstAccessor();
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const Coord j = it.getCoord();
            const Vec3d c = j.asVec3d() * f + Vec3d(o); // the centre, in fine index space
            Coord lo, hi;
            for (int a = 0; a < 3; ++a) {
                lo[a] = int(std::floor(c[a] - f)) + 1;
                hi[a] = int(std::ceil(c[a] + f)) - 1;
            }
            Vec3d sum(0.0);
            for (int x = lo[0]; x <= hi[0]; ++x) {
                const double wx = 1.0 - std::fabs(double(x) - c[0]) / f;
                for (int y = lo[1]; y <= hi[1]; ++y) {
                    const double wy = wx * (1.0 - std::fabs(double(y) - c[1]) / f);
                    for (int z = lo[2]; z <= hi[2]; ++z) {
                        Vec3s v;
                        if (!acc.probeValue(Coord(x, y, z), v)) continue;
                        sum += wy * (1.0 - std::fabs(double(z) - c[2]) / f) * Vec3d(v);
                    }
                }
            }
            const double len = sum.length();
            it.setValue(len > 0.0 ? Vec3s(sum / len) : Vec3s(0.0f));
        }
    });
    for (auto it = fine.beginMeta(); it != fine.endMeta(); ++it) out->insertMeta(it->first, *it->second);
    return out;
}

Vec3SGrid::Ptr coarsenWithin(const Vec3SGrid::Ptr& level, int maxFactor, double boundDegrees)
{
    for (int f = maxFactor; f >= 2; f /= 2) {
        auto c = coarsen(level, f);
        const double mean = coarseningError(*level, *c, f).mean;
        if (mean <= boundDegrees) return c;
        // halving the factor at most about quarters the error (a smooth field's error goes as
        // f^2; Colin27's, the CT head's, dominated by folds and noise, nearly as f): over four
        // times the bound, no finer factor meets it either
        if (mean > 4.0 * boundDegrees) break;
    }
    return level;
}

CoarseningError coarseningError(const Vec3SGrid& fine, const Vec3SGrid& coarse, int factor)
{
    tbb::enumerable_thread_specific<std::vector<float>> parts;
    tree::LeafManager<const Vec3STree> leaves(fine.tree());
    leaves.foreach([&](const Vec3STree::LeafNodeType& leaf, size_t) {
        auto acc = coarse.getConstAccessor();
        auto& out = parts.local();
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            const Vec3s a = *it;
            const Vec3s b = tools::BoxSampler::sample(acc, coarseIndexOf(it.getCoord(), factor));
            const double la = a.length(), lb = b.length();
            if (!(la > 0.0 && lb > 0.0)) continue;
            out.push_back(float(std::acos(std::clamp(double(a.dot(b)) / (la * lb), -1.0, 1.0)) * 180.0 / M_PI));
        }
    });
    std::vector<float> all;
    for (auto& p : parts) all.insert(all.end(), p.begin(), p.end());
    CoarseningError e;
    if (all.empty()) return e;
    double sum = 0.0;
    for (float v : all) sum += v;
    e.mean = sum / double(all.size());
    const size_t k = std::min(all.size() - 1, size_t(std::ceil(0.99 * double(all.size()))) - 1); // nearest rank
    std::nth_element(all.begin(), all.begin() + std::ptrdiff_t(k), all.end());
    e.p99 = all[k];
    return e;
}

} // namespace exshade::stack
