// Shared helpers for exshade's tests: angular error statistics, temp dirs, running the tools.
#pragma once
#include "grids/scenes.h"
#include <openvdb/openvdb.h>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace exshade::tst {

struct AngleStats {
    double mean = 0, p95 = 0, max = 0;
    size_t count = 0;
};
AngleStats stats(std::vector<double> degrees);

/// Angle in degrees between two vectors (0 when both are zero, 180 when one is).
double angleDeg(const openvdb::Vec3d& a, const openvdb::Vec3d& b);

/// Angular error of `field` (world-space vectors at voxels) against the scene's analytic gradient
/// at active voxels whose analytic value lies in [lo, hi] and whose analytic gradient is non-zero,
/// at least `margin` (world units) inside the scene's domain (the box border has no outside data).
AngleStats voxelError(const openvdb::Vec3SGrid& field, const grids::Scene& scene, double lo, double hi,
                      double margin = 0.0);

/// Copies the .vdb `src` to `dst` (file metadata kept) with `edit` applied to its grids: how the
/// tests plant defects in a good stack.
void rewriteVdb(const std::string& src, const std::string& dst, const std::function<void(openvdb::GridPtrVec&)>& edit);
/// `edit` for rewriteVdb that drops the grid called `name`.
std::function<void(openvdb::GridPtrVec&)> withoutGrid(const std::string& name);

/// A fresh directory under the build's temp area.
std::string tempDir(const std::string& name);
/// Runs a shell command; returns the exit status; captures stdout+stderr into `output`.
int run(const std::string& command, std::string* output = nullptr);
std::string bin(const std::string& tool);
bool exists(const std::string& path);

/// The first difference between two grids, leaf by leaf (leaf counts, active tiles, transforms,
/// origins, value masks, every value's bits, active and inactive), or "" when they are the same.
template<typename GridT>
std::string gridDifference(const GridT& a, const GridT& b)
{
    using ValueT = typename GridT::ValueType;
    const auto str = [](const openvdb::Coord& c) {
        return "(" + std::to_string(c.x()) + ", " + std::to_string(c.y()) + ", " + std::to_string(c.z()) + ")";
    };
    if (a.tree().leafCount() != b.tree().leafCount())
        return "leaf counts " + std::to_string(a.tree().leafCount()) + " and " + std::to_string(b.tree().leafCount());
    if (a.tree().hasActiveTiles() || b.tree().hasActiveTiles()) return "active tiles";
    if (a.transform() != b.transform()) return "transforms differ";
    for (auto it = a.tree().cbeginLeaf(); it; ++it) {
        const auto* other = b.tree().probeConstLeaf(it->origin());
        if (!other) return "no leaf at " + str(it->origin());
        if (it->getValueMask() != other->getValueMask()) return "value masks differ in the leaf at " + str(it->origin());
        if (std::memcmp(it->buffer().data(), other->buffer().data(), sizeof(ValueT) * it->SIZE) != 0)
            return "values differ in the leaf at " + str(it->origin());
    }
    return "";
}

} // namespace exshade::tst
