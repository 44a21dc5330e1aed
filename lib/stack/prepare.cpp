#include "stack/prepare.h"
#include "common/error.h"
#include "common/progress.h"
#include "io/vdb_file.h"
#include <Imath/half.h>
#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <optional>
#include <sstream>

namespace exshade::stack {

void PrepOptions::validate() const
{
    smooth.validate();
    if (threads < 0 || threads > 1024) throw UsageError("--threads must be in [0, 1024]");
    if (classify.range && !((*classify.range)[0] <= (*classify.range)[1]))
        throw UsageError("--range: LO must not exceed HI");
    const auto& sp = import.spacing;
    if (!(coarseRatio >= 0.25 && coarseRatio <= 64)) throw UsageError("--coarse-ratio must be in [0.25, 64]");
    if (!(coarseBound >= 0.0 && coarseBound <= 180.0)) throw UsageError("--coarse-bound must be in [0, 180]");
    if (import.spacingGiven && !(sp[0] * sp[1] * sp[2] >= 3e-15))
        throw UsageError("--spacing: the product of the three spacings must be at least 3e-15 (OpenVDB's scale maps)");
}

namespace {

/// Resource bound, before the work: the gradient and every normal level hold a Vec3 per voxel
/// of N (the visible set, dilated), smoothing two more, all in leaves of ~15% overhead.
void checkMemory(const io::Volume& volume, double voxels, const PrepOptions& o)
{
    const double need = voxels * (12.0 * double(o.smooth.levels + 3) + 8.0) * 1.15;
    const double limit = double(io::memoryLimitBytes());
    if (need > limit) {
        std::ostringstream os;
        os << std::fixed << std::setprecision(0) << "its " << voxels << " visible voxels need about "
           << need / 1048576.0 << " MiB for the gradient and " << o.smooth.levels << " normal level(s), more than the "
           << limit / 1048576.0 << " MiB limit (physical memory, or EXSHADE_MEMORY_LIMIT_MB): raise --threshold "
           << "or use fewer --levels";
        throw FileError(volume.source, os.str());
    }
}

/// V's box grown by `by` voxels and clipped to the data box: by 1, N's box exactly (a
/// dilation's), by 1 + the estimator's radius, D's.
openvdb::CoordBBox grownVisibleBox(const openvdb::CoordBBox& visibleBox, int by, const std::optional<openvdb::CoordBBox>& dataBox)
{
    openvdb::CoordBBox b = visibleBox;
    if (b.empty()) return b;
    b.expand(by);
    if (dataBox) b.intersect(*dataBox);
    return b;
}

/// The smoothing with its scale resolved: given, or defaultScale of the diagonal of N's world
/// bounding box (of the smallest spacing when N is empty).
SmoothOptions resolvedSmoothing(const SmoothOptions& smooth, const openvdb::CoordBBox& visibleBox,
                                const std::optional<openvdb::CoordBBox>& dataBox, const openvdb::math::Transform& transform)
{
    SmoothOptions s = smooth;
    if (s.scale > 0.0) return s;
    const openvdb::Vec3d vs = transform.voxelSize();
    const double minSpacing = std::min({vs[0], vs[1], vs[2]});
    const openvdb::CoordBBox nb = grownVisibleBox(visibleBox, 1, dataBox);
    openvdb::Vec3d lo(INFINITY), hi(-INFINITY);
    for (int k = 0; k < 8 && !nb.empty(); ++k) {
        const openvdb::Vec3d w = transform.indexToWorld(openvdb::Vec3d((k & 1) ? nb.max()[0] : nb.min()[0],
                                                                        (k & 2) ? nb.max()[1] : nb.min()[1],
                                                                        (k & 4) ? nb.max()[2] : nb.min()[2]));
        lo = openvdb::math::minComponent(lo, w);
        hi = openvdb::math::maxComponent(hi, w);
    }
    const double diag = nb.empty() ? minSpacing : (hi - lo).length();
    s.scale = defaultScale(diag, minSpacing);
    return s;
}

/// The stack's metadata: how it was made (estimator, filter, the smoothing at `scale`), the
/// classification's threshold and statistics, and the source's frame.
void fillInfo(StackInfo& in, const io::Volume& volume, const classify::Result& c, const PrepOptions& o, double scale)
{
    in.estimator = gradient::estimatorName(o.estimator);
    in.filter = filterName(o.smooth.filter);
    in.source = volume.source;
    in.valueTransform = volume.valueTransform;
    in.thresholdRule = c.rule;
    in.thresholdLo = c.lo;
    in.thresholdHi = std::isfinite(c.hi) ? c.hi : 3.4e38;
    in.valueMin = c.stats.min;
    in.valueMax = c.stats.max;
    in.otsu = c.stats.otsu;
    in.p01 = c.stats.p01;
    in.p50 = c.stats.p50;
    in.p99 = c.stats.p99;
    in.scale = scale;
    in.rangeSigma = o.smooth.rangeSigma;
    in.densitySigma = o.smooth.densitySigma;
    in.denseTaps = o.smooth.denseTaps;
    for (int i = 0; i < o.smooth.levels; ++i) in.levelSigmas.push_back(levelSigma(scale, i));
    in.up = volume.up;
    in.frame = io::frameName(volume.frame);
    in.frameSource = volume.frameSource;
    in.half = o.half;
}

/// Whether every value of `g` (its background, tiles and voxels) is a half exactly.
bool exactInHalf(const openvdb::FloatGrid& g)
{
    const auto exact = [](float v) { return float(half(v)) == v; };
    if (!exact(g.background())) return false;
    for (auto it = g.tree().cbeginValueAll(); it; ++it)
        if (!exact(*it)) return false;
    return true;
}

} // namespace

CascadeInput cascadeInput(const classify::Result& c, const std::optional<openvdb::CoordBBox>& dataBox, const PrepOptions& o)
{
    const openvdb::Vec3d vs = c.density->voxelSize();
    const double minSpacing = std::min({vs[0], vs[1], vs[2]});
    CascadeInput in;
    in.density = c.density.get();
    in.normals = c.normals.get();
    in.dataBox = dataBox;
    in.estimator = o.estimator;
    in.minLength = float(1e-6 * std::max(1e-30, c.stats.max - c.stats.min) / minSpacing);
    in.smooth = resolvedSmoothing(o.smooth, c.visibleBox, dataBox, c.density->transform());
    in.keepGradient = o.keepGradient;
    return in;
}

namespace {

/// The stack from the classification and the cascade: metadata, and unless at full resolution,
/// levels 1.. on coarser grids and half storage.
void finish(PrepResult& r, const io::Volume& volume, const PrepOptions& o, double scale, Cascade normals,
            const std::function<void(const std::string&)>& lap)
{
    const auto& c = r.classification;
    const openvdb::Vec3d vs = c.density->voxelSize();
    Stack& s = r.stack;
    s.density = c.density;
    s.gradient = normals.gradient; // only when kept
    s.levels = normals.levels;
    fillInfo(s.info, volume, c, o, scale);
    if (!o.fullResolution) {
        // levels 1.. on grids as coarse as their smoothing allows; half normals; a half density
        // when every value it holds is a half exactly (an 8-bit scan's are)
        const double maxSpacing = std::max({vs[0], vs[1], vs[2]});
        for (size_t i = 1; i < s.levels.size(); ++i)
            s.levels[i] = coarsenWithin(s.levels[i], coarseFactor(s.info.levelSigmas[i], maxSpacing, o.coarseRatio),
                                        o.coarseBound);
        s.info.halfNormals = true;
        // (not with the gradient kept: it would be halved with the density, and lose)
        s.info.half = s.info.half || (!o.keepGradient && exactInHalf(*s.density));
        lap("coarsen");
    }
}

} // namespace

PrepResult prepare(io::Volume volume, const PrepOptions& o)
{
    o.validate();
    PrepResult r;
    Timer t;
    auto lap = [&](const std::string& stage) { r.times.push_back({stage, t.seconds(), peakMemoryBytes()}); t.reset(); };

    auto copts = o.classify;
    copts.estimatorRadius = gradient::estimatorRadius(o.estimator);
    r.classification = classify::classify(volume, copts);
    const auto& c = r.classification;
    volume.density.reset(); // the stored density is a copy: the source is not read again
    lap("classify");

    checkMemory(volume, double(c.normals->activeVoxelCount()), o);
    const CascadeInput in = cascadeInput(c, volume.dataBox, o);
    std::optional<Progress> bar; // from the first smoothing step on
    CascadeHooks hooks;
    hooks.onGradient = [&] {
        lap("gradient " + gradient::estimatorName(o.estimator));
        bar.emplace("smooth " + filterName(o.smooth.filter), uint64_t(std::max(1, o.smooth.levels - 1)), o.progress);
    };
    hooks.onLevel = [&] { bar->add(1); };
    Cascade normals = cascade(in, std::nullopt, hooks);
    if (bar) bar->finish();
    lap("smooth " + filterName(o.smooth.filter) + " x" + std::to_string(o.smooth.levels - 1));
    finish(r, volume, o, in.smooth.scale, std::move(normals), lap);
    return r;
}

PartPlan planFor(const classify::Choice& choice, const openvdb::math::Transform& transform,
                 const std::optional<openvdb::CoordBBox>& dataBox, const PrepOptions& o, std::vector<openvdb::CoordBBox> boxes)
{
    o.validate();
    if (o.smooth.filter == Filter::GaussianDirect)
        throw UsageError("--filter " + filterName(o.smooth.filter) + " has no reach: it runs on the whole volume only");
    PartPlan b;
    b.choice = choice;
    b.radius = gradient::estimatorRadius(o.estimator);
    CascadeInput reachOf;
    reachOf.estimator = o.estimator;
    // on a copy of the source's transform, as the stored density's is (a copied map's voxel size
    // may differ in the last bit, and with it the scale the whole prep records)
    const openvdb::math::Transform::Ptr stored = transform.copy();
    reachOf.smooth = resolvedSmoothing(o.smooth, choice.visibleBox, dataBox, *stored);
    b.smooth = reachOf.smooth;
    b.margin = *cascadeReach(reachOf, stored->voxelSize()) + openvdb::Coord(1 + std::max(1, b.radius));
    b.boxes = std::move(boxes);
    return b;
}

classify::Choice chooseFor(const io::Volume& volume, const PrepOptions& o)
{
    o.validate();
    auto copts = o.classify;
    copts.estimatorRadius = gradient::estimatorRadius(o.estimator);
    return classify::choose(volume, copts);
}

openvdb::CoordBBox storedBounds(const classify::Choice& choice, const std::optional<openvdb::CoordBBox>& dataBox, const PrepOptions& o)
{
    // D lies within V's box grown by 1 + the estimator's radius
    return grownVisibleBox(choice.visibleBox, 1 + std::max(1, gradient::estimatorRadius(o.estimator)), dataBox);
}

PartPlan planCubes(const io::Volume& volume, const PrepOptions& o, int size)
{
    if (size < 8 || size % 8) throw UsageError("the brick size must be a positive multiple of 8");
    const classify::Choice choice = chooseFor(volume, o); // (planFor checks the filter has a reach)
    return planFor(choice, volume.density->transform(), volume.dataBox, o,
                   brickBoxes(storedBounds(choice, volume.dataBox, o), size));
}

namespace {
/// The box a part's grids hold: its owned box grown by the halo a trilinear sample at its faces reads.
openvdb::CoordBBox heldBox(const openvdb::CoordBBox& owned)
{
    openvdb::CoordBBox held = owned;
    held.expand(1);
    return held;
}
/// The source region a brick reads: the brick grown by the plan's margin.
openvdb::CoordBBox brickRegion(const PartPlan& plan, const openvdb::CoordBBox& brick)
{
    return openvdb::CoordBBox(brick.min() - plan.margin, brick.max() + plan.margin);
}
} // namespace

openvdb::CoordBBox partRegion(const PartPlan& plan, const openvdb::CoordBBox& box)
{
    return brickRegion(plan, heldBox(box));
}

namespace {

/// One brick: V, N and D from the source within `box` grown by the plan's margin, and the
/// cascade over `box`; the sets clipped to `box`.
std::pair<classify::Result, Cascade> prepareBrick(const io::Volume& volume, const PrepOptions& o, const PartPlan& b,
                                                 const openvdb::CoordBBox& box)
{
    classify::Result part{b.choice, classify::sets(volume, b.choice, b.radius, brickRegion(b, box))};
    const CascadeInput in = cascadeInput(part, volume.dataBox, o);
    Cascade normals = cascade(in, box);
    part.visible->tree().clip(box);
    part.normals->tree().clip(box);
    part.density->tree().clip(box);
    return {std::move(part), std::move(normals)};
}

} // namespace

PrepResult prepareInBricks(const io::Volume& volume, const PrepOptions& o, int brickSize)
{
    PrepResult r;
    Timer t;
    auto lap = [&](const std::string& stage) { r.times.push_back({stage, t.seconds(), peakMemoryBytes()}); t.reset(); };
    const PartPlan b = planCubes(volume, o, brickSize);
    // N is V dilated by one voxel: at most 27 times V, and within V's box grown by one
    checkMemory(volume, std::min(27.0 * double(b.choice.visibleCount), double(grownVisibleBox(b.choice.visibleBox, 1, volume.dataBox).volume())), o);
    Cascade normals;
    classify::Sets whole;
    for (const auto& box : b.boxes) {
        auto [part, brick] = prepareBrick(volume, o, b, box);
        mergeBrick(normals, std::move(brick));
        mergeDisjoint(whole.visible, part.visible);
        mergeDisjoint(whole.normals, part.normals);
        mergeDisjoint(whole.density, part.density);
    }
    r.classification = classify::Result{b.choice, std::move(whole)};
    lap("classify, gradient and smooth in bricks of " + std::to_string(brickSize));
    finish(r, volume, o, b.smooth.scale, std::move(normals), lap);
    return r;
}

PrepResult prepareParts(const io::Volume& volume, const PrepOptions& o, const PartPlan& b, const std::vector<size_t>& which,
                        const std::function<void(Stack&& part, const openvdb::CoordBBox& owned, size_t index)>& onPart)
{
    if (o.fullResolution) throw UsageError("--full-resolution applies to a stack written whole, not in parts");
    PrepResult r;
    Timer t;
    // a part computes N within at most its region at once (and N is V dilated by one voxel: at
    // most 27 times V): the bound of what it holds
    double largest = 0.0;
    for (const size_t i : which) largest = std::max(largest, double(partRegion(b, b.boxes.at(i)).volume()));
    checkMemory(volume, std::min(largest, 27.0 * double(b.choice.visibleCount)), o);
    const classify::Result none{b.choice, {}};
    fillInfo(r.stack.info, volume, none, o, b.smooth.scale);
    r.stack.info.halfNormals = true;
    r.classification = none;
    for (const size_t i : which) {
        const openvdb::CoordBBox& box = b.boxes[i];
        auto [sets, normals] = prepareBrick(volume, o, b, heldBox(box));
        // (a part with nothing stored is written too: the parts tile the bounds, as a render
        // over MPI ranks needs them to, docs/STACK_FORMAT.md)
        Stack part;
        part.density = sets.density;
        part.gradient = normals.gradient;
        part.levels = normals.levels;
        // D without N: the density is stored here, the normals have no voxel
        const auto empty = [&](const std::string& name, openvdb::VecType type) {
            auto g = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
            g->setTransform(part.density->transform().copy());
            g->setName(name);
            g->setVectorType(type);
            return g;
        };
        if (o.keepGradient && !part.gradient) part.gradient = empty("gradient", openvdb::VEC_COVARIANT);
        for (int l = int(part.levels.size()); l < o.smooth.levels; ++l)
            part.levels.push_back(empty("normal_level_" + std::to_string(l), openvdb::VEC_COVARIANT_NORMALIZE));
        fillInfo(part.info, volume, sets, o, b.smooth.scale);
        part.info.halfNormals = true;
        // half only where that is lossless: the values are those of the whole stack either way
        part.info.half = o.half || (!o.keepGradient && exactInHalf(*part.density));
        onPart(std::move(part), box, i);
    }
    r.times.push_back({"classify, gradient and smooth in parts", t.seconds(), peakMemoryBytes()});
    return r;
}

PrepResult prepareInParts(const io::Volume& volume, const PrepOptions& o, int partSize,
                          const std::function<void(Stack&& part, const openvdb::CoordBBox& owned)>& onPart)
{
    const PartPlan plan = planCubes(volume, o, partSize);
    std::vector<size_t> all(plan.boxes.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    return prepareParts(volume, o, plan, all, [&](Stack&& part, const openvdb::CoordBBox& owned, size_t) {
        onPart(std::move(part), owned);
    });
}

PrepResult prepareFile(const std::string& input, const PrepOptions& o)
{
    o.validate();
    Timer t;
    io::Volume v = io::importVolume(input, o.import);
    const double importSeconds = t.seconds();
    const uint64_t importPeak = peakMemoryBytes();
    const std::string format = v.format;
    auto r = prepare(std::move(v), o);
    r.times.insert(r.times.begin(), StageTime{"import " + format, importSeconds, importPeak});
    return r;
}

} // namespace exshade::stack
