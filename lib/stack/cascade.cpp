#include "stack/cascade.h"
#include "common/error.h"
#include <string>

namespace exshade::stack {

using namespace openvdb;

namespace {

/// The reach of each smoothing step k (level k -> k + 1); none for gaussian-direct.
std::optional<std::vector<Coord>> stepReaches(const CascadeInput& in, const Vec3d& spacing)
{
    std::vector<Coord> steps;
    for (int k = 0; k + 1 < in.smooth.levels; ++k) {
        const auto r = stepReach(in.smooth, levelKernel(in.smooth.scale, k, spacing));
        if (!r) return std::nullopt;
        steps.emplace_back((*r)[0], (*r)[1], (*r)[2]);
    }
    return steps;
}

/// Whether `mask` has an active voxel or tile whose box meets `box` (a leaf's or tile's box,
/// not its voxels: enough to skip a brick with nothing of N near it).
bool touches(const MaskTree& mask, const CoordBBox& box)
{
    for (auto it = mask.cbeginLeaf(); it; ++it)
        if (it->getNodeBoundingBox().hasOverlap(box)) return true;
    auto tiles = mask.cbeginValueOn();
    tiles.setMaxDepth(MaskTree::ValueOnCIter::LEAF_DEPTH - 1); // the tiles, not every voxel
    for (auto& it = tiles; it; ++it) {
        CoordBBox b;
        it.getBoundingBox(b);
        if (b.hasOverlap(box)) return true;
    }
    return false;
}

} // namespace

std::optional<Coord> cascadeReach(const CascadeInput& in, const Vec3d& spacing)
{
    const auto steps = stepReaches(in, spacing);
    if (!steps) return std::nullopt;
    Coord r(gradient::estimatorRadius(in.estimator));
    for (const Coord& s : *steps) r += s;
    return r;
}

Cascade cascade(const CascadeInput& in, const std::optional<CoordBBox>& owned, const CascadeHooks& hooks)
{
    if (!in.density || !in.normals) throw Error("internal: cascade: no density or normal set");
    in.smooth.validate();
    if (!(in.smooth.scale > 0.0)) throw Error("internal: cascade: the smoothing scale is not resolved");
    Cascade c;
    // a brick that holds all of N (one part, one rank's) is the whole cascade: the same values,
    // without the brick's copies and clipping
    const CoordBBox nBox = owned ? in.normals->evalActiveVoxelBoundingBox() : CoordBBox();
    const bool whole = !owned || (!nBox.empty() && owned->isInside(nBox));
    if (whole && owned && !stepReaches(in, in.density->voxelSize()))
        throw Error("internal: cascade: " + filterName(in.smooth.filter) + " has no reach: run it whole");
    if (whole) {
        c.gradient = gradient::estimate(*in.density, *in.normals, in.dataBox, in.estimator);
        auto level0 = gradient::normalize(*c.gradient, in.minLength);
        if (!in.keepGradient) c.gradient.reset(); // not read again: free it before the smoothing
        if (hooks.onGradient) hooks.onGradient();
        c.levels = buildLevels(level0, in.density, in.smooth, hooks.onLevel);
        return c;
    }
    const Vec3d spacing = in.density->voxelSize();
    const auto steps = stepReaches(in, spacing);
    if (!steps) throw Error("internal: cascade: " + filterName(in.smooth.filter) + " has no reach: run it whole");
    if (!touches(in.normals->tree(), *owned)) return c; // nothing of N here
    // need[k]: how far around `owned` level k must be right, for the steps after it to be
    const int L = in.smooth.levels;
    std::vector<Coord> need(size_t(L), Coord(0));
    for (int k = L - 2; k >= 0; --k) need[size_t(k)] = need[size_t(k + 1)] + (*steps)[size_t(k)];
    const auto grown = [&](const Coord& m) { return CoordBBox(owned->min() - m, owned->max() + m); };

    auto where = in.normals->deepCopy();
    where->tree().clip(grown(need[0]));
    c.gradient = gradient::estimate(*in.density, *where, in.dataBox, in.estimator);
    where.reset();
    auto level = gradient::normalize(*c.gradient, in.minLength);
    if (in.keepGradient) c.gradient->tree().clip(*owned);
    else c.gradient.reset();
    if (hooks.onGradient) hooks.onGradient();
    level->setName("normal_level_0");
    c.levels.push_back(level);
    for (int k = 0; k + 1 < L; ++k) {
        auto next = smoothLevel(*c.levels.back(), in.density, in.smooth, levelKernel(in.smooth.scale, k, spacing));
        next->tree().clip(grown(need[size_t(k + 1)])); // the rest is not read, nor right
        next->setName("normal_level_" + std::to_string(k + 1));
        c.levels.push_back(next);
        if (hooks.onLevel) hooks.onLevel();
    }
    for (auto& l : c.levels) l->tree().clip(*owned);
    return c;
}

std::vector<CoordBBox> brickBoxes(const CoordBBox& bounds, int size)
{
    if (size < 8 || size % 8) throw Error("internal: brickBoxes: size " + std::to_string(size) + " is not a multiple of 8");
    std::vector<CoordBBox> boxes;
    if (bounds.empty()) return boxes;
    const auto down = [size](int v) { return v >= 0 ? v / size * size : -((-v + size - 1) / size) * size; };
    for (int x = down(bounds.min()[0]); x <= bounds.max()[0]; x += size)
        for (int y = down(bounds.min()[1]); y <= bounds.max()[1]; y += size)
            for (int z = down(bounds.min()[2]); z <= bounds.max()[2]; z += size)
                boxes.emplace_back(Coord(x, y, z), Coord(x + size - 1, y + size - 1, z + size - 1));
    return boxes;
}

void mergeBrick(Cascade& whole, Cascade&& brick)
{
    mergeDisjoint(whole.gradient, brick.gradient);
    if (brick.levels.empty()) return;
    if (whole.levels.empty()) {
        whole.levels = std::move(brick.levels);
        return;
    }
    if (whole.levels.size() != brick.levels.size()) throw Error("internal: mergeBrick: level counts differ");
    for (size_t i = 0; i < brick.levels.size(); ++i) mergeDisjoint(whole.levels[i], brick.levels[i]);
}

} // namespace exshade::stack
