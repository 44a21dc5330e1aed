#include "classify/classify.h"
#include "common/error.h"
#include <openvdb/tools/Count.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

namespace exshade::classify {

using namespace openvdb;

namespace {

constexpr int kBins = 4096;

struct Histogram {
    double lo, hi;
    std::vector<double> counts = std::vector<double>(kBins, 0.0);
    int bin(double v) const
    {
        if (hi <= lo) return 0;
        return std::clamp(int((v - lo) / (hi - lo) * kBins), 0, kBins - 1);
    }
    double centre(int b) const { return lo + (b + 0.5) / kBins * (hi - lo); }
    double percentile(double p) const
    {
        double total = 0;
        for (double c : counts) total += c;
        if (total <= 0) return lo;
        const double target = p / 100.0 * total;
        double acc = 0;
        for (int b = 0; b < kBins; ++b) {
            acc += counts[b];
            if (acc >= target) return centre(b);
        }
        return hi;
    }
    double otsu() const
    {
        double total = 0, sum = 0;
        for (int b = 0; b < kBins; ++b) { total += counts[b]; sum += counts[b] * centre(b); }
        double wB = 0, sumB = 0, best = -1, thr = lo;
        for (int b = 0; b < kBins - 1; ++b) {
            wB += counts[b];
            if (wB <= 0) continue;
            const double wF = total - wB;
            if (wF <= 0) break;
            sumB += counts[b] * centre(b);
            const double mB = sumB / wB, mF = (sum - sumB) / wF;
            const double between = wB * wF * (mB - mF) * (mB - mF);
            if (between > best) { best = between; thr = lo + (b + 1.0) / kBins * (hi - lo); }
        }
        return thr;
    }
};

/// Histogram of the grid's active values, plus `extra` voxels at the background value (the
/// inactive part of a dense data box).
template<typename Pred>
Histogram histogram(const FloatGrid& grid, double lo, double hi, double extra, Pred keep)
{
    Histogram h{lo, hi};
    tree::LeafManager<const FloatTree> leaves(grid.tree());
    tbb::enumerable_thread_specific<std::vector<double>> local(std::vector<double>(kBins, 0.0));
    leaves.foreach([&](const FloatTree::LeafNodeType& leaf, size_t) {
        auto& c = local.local();
        for (auto it = leaf.cbeginValueOn(); it; ++it)
            if (keep(*it)) c[h.bin(*it)] += 1.0;
    });
    for (const auto& c : local)
        for (int b = 0; b < kBins; ++b) h.counts[b] += c[b];
    auto tiles = grid.tree().cbeginValueOn();
    tiles.setMaxDepth(FloatTree::ValueOnCIter::LEAF_DEPTH - 1); // the tiles, not every voxel
    for (auto& it = tiles; it; ++it)
        if (keep(*it)) h.counts[h.bin(*it)] += double(it.getVoxelCount());
    if (extra > 0 && keep(grid.background())) h.counts[h.bin(grid.background())] += extra;
    return h;
}

/// Whether a value lies in the visible range [lo, hi].
struct InRange {
    float lo, hi;
    bool operator()(float v) const { return v >= lo && v <= hi; }
};

/// Value range over the data: the active values, and for a dense box the background too (it
/// stands for the inactive voxels of the box).
std::pair<float, float> valueRange(const io::Volume& volume)
{
    const FloatGrid& src = *volume.density;
    float vmin = src.background(), vmax = src.background();
    if (src.activeVoxelCount() > 0) {
        const auto mm = tools::minMax(src.tree());
        vmin = volume.dataBox ? std::min(vmin, mm.min()) : mm.min();
        vmax = volume.dataBox ? std::max(vmax, mm.max()) : mm.max();
    }
    return {vmin, vmax};
}

/// The visible range and its rule: --range, --threshold, or halfway from the minimum to Otsu's.
void chooseRange(const Options& options, float vmin, double otsu, Choice& r)
{
    if (options.range) {
        r.lo = (*options.range)[0];
        r.hi = (*options.range)[1];
        r.rule = "--range";
    } else if (options.threshold) {
        r.lo = *options.threshold;
        r.hi = INFINITY;
        r.rule = "--threshold";
    } else {
        r.lo = vmin + 0.5 * (otsu - vmin);
        if (!(r.lo > vmin)) r.lo = std::nextafter(float(vmin), INFINITY);
        r.hi = INFINITY;
        r.rule = "default: halfway from the minimum to Otsu's threshold";
    }
}

/// V: the visible voxels (leaves, tiles, and for a dense box its inactive voxels when the
/// background is visible) within `region` (everywhere when empty); a visible background without
/// a data box is a FileError.
MaskGrid::Ptr visibleMask(const io::Volume& volume, const InRange& inRange, const std::optional<CoordBBox>& region)
{
    const FloatGrid& src = *volume.density;
    if (!volume.dataBox && inRange(src.background()))
        throw FileError(volume.source, "the background value " + std::to_string(src.background()) +
                                           " is inside the visible range, so the visible set is unbounded; "
                                           "raise --threshold");
    auto visible = MaskGrid::create(false);
    visible->setTransform(src.transform().copy());
    MaskTree& vt = visible->tree();
    tree::LeafManager<const FloatTree> leaves(src.tree());
    std::vector<MaskTree::LeafNodeType*> made(leaves.leafCount(), nullptr);
    leaves.foreach([&](const FloatTree::LeafNodeType& leaf, size_t i) {
        if (region && !region->hasOverlap(leaf.getNodeBoundingBox())) return;
        const bool inside = !region || region->isInside(leaf.getNodeBoundingBox());
        auto* m = new MaskTree::LeafNodeType(leaf.origin(), false);
        bool any = false;
        for (auto it = leaf.cbeginValueOn(); it; ++it)
            if (inRange(*it) && (inside || region->isInside(it.getCoord()))) { m->setValueOn(it.pos()); any = true; }
        if (any) made[i] = m; else delete m;
    });
    for (auto* m : made)
        if (m) vt.addLeaf(m);
    const auto fill = [&](CoordBBox b) {
        if (region) b.intersect(*region);
        if (!b.empty()) vt.sparseFill(b, true, true);
    };
    auto tiles = src.tree().cbeginValueOn();
    tiles.setMaxDepth(FloatTree::ValueOnCIter::LEAF_DEPTH - 1); // the tiles, not every voxel
    for (auto& it = tiles; it; ++it)
        if (inRange(*it)) {
            CoordBBox b; it.getBoundingBox(b);
            fill(b);
        }
    if (volume.dataBox && inRange(src.background())) fill(*volume.dataBox);
    vt.voxelizeActiveTiles();
    return visible;
}

/// `mask` dilated by `radius` voxels (26-neighbourhood), clipped to the data box and `region`.
MaskGrid::Ptr dilated(const MaskGrid& mask, int radius, const std::optional<CoordBBox>& dataBox,
                      const std::optional<CoordBBox>& region)
{
    auto d = mask.deepCopy();
    tools::dilateActiveValues(d->tree(), radius, tools::NN_FACE_EDGE_VERTEX, tools::EXPAND_TILES);
    if (dataBox) d->tree().clip(*dataBox);
    if (region) d->tree().clip(*region);
    return d;
}

/// The stored density: the source's own values on the voxels of `stored`, class fog volume,
/// named "density".
FloatGrid::Ptr storedDensity(const FloatGrid& src, const MaskGrid& stored)
{
    auto density = FloatGrid::create(src.background());
    density->setTransform(src.transform().copy());
    density->setName("density");
    density->setGridClass(GRID_FOG_VOLUME);
    density->tree().topologyUnion(stored.tree());
    density->tree().voxelizeActiveTiles();
    tree::LeafManager<FloatTree> leaves(density->tree());
    leaves.foreach([&](FloatTree::LeafNodeType& leaf, size_t) {
        auto acc = src.getConstAccessor();
        for (Index i = 0; i < leaf.SIZE; ++i) leaf.setValueOnly(i, acc.getValue(leaf.offsetToGlobalCoord(i)));
    });
    return density;
}

} // namespace

namespace {

/// choose(), and the V it counted.
std::pair<Choice, MaskGrid::Ptr> chooseWithMask(const io::Volume& volume, const Options& options)
{
    const FloatGrid& src = *volume.density;
    Choice r;
    const auto [vmin, vmax] = valueRange(volume);
    r.stats.min = vmin;
    r.stats.max = vmax;
    double inactiveInBox = 0;
    if (volume.dataBox)
        inactiveInBox = double(volume.dataBox->volume()) - double(src.activeVoxelCount());
    const auto all = histogram(src, vmin, vmax, inactiveInBox, [](float) { return true; });
    r.stats.otsu = all.otsu();

    chooseRange(options, vmin, r.stats.otsu, r);
    const InRange inRange{float(r.lo), float(r.hi)};

    auto visible = visibleMask(volume, inRange, std::nullopt);
    r.visibleCount = visible->activeVoxelCount();
    if (r.visibleCount == 0) {
        std::ostringstream os;
        os << "no voxel is visible: values span [" << vmin << ", " << vmax << "] and the visible range is ["
           << r.lo << ", " << r.hi << "]";
        throw FileError(volume.source, os.str());
    }
    r.visibleBox = visible->evalActiveVoxelBoundingBox();
    const double visibleInBox = volume.dataBox && inRange(src.background()) ? inactiveInBox : 0;
    const auto vis = histogram(src, vmin, vmax, visibleInBox, inRange);
    r.stats.p01 = vis.percentile(1);
    r.stats.p50 = vis.percentile(50);
    r.stats.p99 = vis.percentile(99);
    return {r, visible};
}

/// N and D from V (26-neighbourhood dilations, clipped to the data box and `region`), and D's values.
Sets setsFrom(const io::Volume& volume, MaskGrid::Ptr visible, int estimatorRadius, const std::optional<CoordBBox>& region)
{
    Sets s;
    s.visible = std::move(visible);
    s.normals = dilated(*s.visible, 1, volume.dataBox, region);
    const auto storedMask = dilated(*s.normals, std::max(1, estimatorRadius), volume.dataBox, region);
    s.density = storedDensity(*volume.density, *storedMask);
    return s;
}

} // namespace

Choice choose(const io::Volume& volume, const Options& options) { return chooseWithMask(volume, options).first; }

Sets sets(const io::Volume& volume, const Choice& choice, int estimatorRadius, const std::optional<CoordBBox>& region)
{
    const InRange inRange{float(choice.lo), float(choice.hi)};
    return setsFrom(volume, visibleMask(volume, inRange, region), estimatorRadius, region);
}

Result classify(const io::Volume& volume, const Options& options)
{
    auto [choice, visible] = chooseWithMask(volume, options);
    return Result{choice, setsFrom(volume, std::move(visible), options.estimatorRadius, std::nullopt)};
}

} // namespace exshade::classify
