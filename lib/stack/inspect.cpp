#include "stack/inspect.h"
#include "stack/parts.h"
#include "stack/coarsen.h"
#include <openvdb/tools/Interpolation.h>
#include "common/error.h"
#include "io/vdb_file.h"
#include "stack/stack_file.h"
#include <openvdb/tree/LeafManager.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <sstream>

namespace exshade::stack {

using namespace openvdb;

namespace {

/// Statistics over a list of (value, count) with 20 histogram bins; finite values only.
Stats statistics(std::vector<std::pair<float, uint64_t>>& v)
{
    Stats s;
    v.erase(std::remove_if(v.begin(), v.end(), [](const auto& p) { return !std::isfinite(p.first); }), v.end());
    if (v.empty()) return s;
    std::sort(v.begin(), v.end());
    double n = 0, sum = 0, sum2 = 0;
    for (const auto& [x, c] : v) { n += double(c); sum += double(x) * c; sum2 += double(x) * x * c; }
    s.min = v.front().first;
    s.max = v.back().first;
    s.mean = sum / n;
    s.stddev = std::sqrt(std::max(0.0, sum2 / n - s.mean * s.mean));
    for (int p : {1, 5, 25, 50, 75, 95, 99}) {
        const double target = p / 100.0 * (n - 1);
        double acc = 0;
        for (const auto& [x, c] : v) {
            acc += double(c);
            if (acc > target) { s.percentiles[p] = x; break; }
        }
    }
    s.histogram.assign(20, 0);
    const double w = s.max > s.min ? (s.max - s.min) / 20.0 : 1.0;
    for (const auto& [x, c] : v) s.histogram[std::min(19, int((x - s.min) / w))] += c;
    return s;
}

std::string metaText(const Metadata& m)
{
    return m.str();
}

template<typename GridT>
void countNodes(const GridT& g, GridFacts& f)
{
    f.leaves = g.tree().leafCount();
    f.tiles = g.tree().activeTileCount();
}

/// Node counts, dense size, NaN/Inf counts and the (value, voxel count) list of a scalar grid.
template<typename GridT>
void scalarFacts(const GridT& g, GridFacts& f, std::vector<std::pair<float, uint64_t>>& vals)
{
    f.isScalar = true;
    countNodes(g, f);
    f.denseBytes = f.indexBox.empty() ? 0 : f.indexBox.volume() * sizeof(typename GridT::ValueType);
    for (auto it = g.cbeginValueOn(); it; ++it) {
        const auto v = *it;
        if (std::isnan(v)) ++f.nanCount;
        else if (std::isinf(v)) ++f.infCount;
        vals.push_back({float(v), it.getVoxelCount()});
    }
}

/// Node counts, dense size, NaN/Inf and zero-vector counts, the shortest non-zero length and the
/// (length, voxel count) list of a Vec3s grid; NaN and Inf vectors are counted, not listed.
void vectorFacts(const Vec3SGrid& g, GridFacts& f, std::vector<std::pair<float, uint64_t>>& vals)
{
    f.isVector = true;
    countNodes(g, f);
    f.denseBytes = f.indexBox.empty() ? 0 : f.indexBox.volume() * sizeof(Vec3s);
    double minNZ = INFINITY;
    for (auto it = g.cbeginValueOn(); it; ++it) {
        const Vec3s v = *it;
        const auto c = it.getVoxelCount();
        bool nan = false, inf = false;
        for (int k = 0; k < 3; ++k) { nan |= std::isnan(v[k]); inf |= std::isinf(v[k]); }
        if (nan) { f.nanCount += c; continue; }
        if (inf) { f.infCount += c; continue; }
        if (v == Vec3s(0.0f)) f.zeroVectors += c;
        else minNZ = std::min(minNZ, double(v.length()));
        vals.push_back({v.length(), c});
    }
    f.minNonZeroLength = std::isfinite(minNZ) ? minNZ : 0.0;
}

/// The facts of one grid; a Vec3s grid named as a normal level is also entered in `levels`.
GridFacts gridFacts(const GridBase::Ptr& g, std::map<std::string, Vec3SGrid::Ptr>& levels)
{
    GridFacts f;
    f.name = g->getName();
    f.valueType = g->valueType();
    f.gridClass = GridBase::gridClassToString(g->getGridClass());
    f.vectorType = GridBase::vecTypeToString(g->getVectorType());
    f.voxelSize = g->voxelSize();
    f.transform = g->constTransformPtr();
    f.indexBox = g->evalActiveVoxelBoundingBox();
    f.activeVoxels = g->activeVoxelCount();
    f.memory = g->memUsage();
    f.savedAsHalf = g->saveFloatAsHalf();
    for (auto m = g->beginMeta(); m != g->endMeta(); ++m) f.metadata[m->first] = metaText(*m->second);
    if (!f.indexBox.empty()) {
        const BBoxd wb = g->transform().indexToWorld(f.indexBox);
        f.worldMin = wb.min();
        f.worldMax = wb.max();
    }
    std::vector<std::pair<float, uint64_t>> vals;
    if (auto fg = GridBase::grid<FloatGrid>(g)) {
        scalarFacts(*fg, f, vals);
    } else if (auto dg = GridBase::grid<DoubleGrid>(g)) {
        scalarFacts(*dg, f, vals);
    } else if (auto vg = GridBase::grid<Vec3SGrid>(g)) {
        vectorFacts(*vg, f, vals);
        if (f.name.rfind("normal_level_", 0) == 0) levels[f.name] = vg;
    } else {
        f.leaves = g->baseTreePtr() ? g->baseTree().leafCount() : 0;
    }
    f.values = statistics(vals);
    return f;
}

/// The mean angle, in degrees, between two normal levels over the active voxels of `self` where
/// both are non-zero (longer than 0.5); none when there is no such voxel.
std::optional<double> meanAngle(const Vec3SGrid& prev, const Vec3SGrid& self)
{
    auto acc = prev.getConstAccessor();
    const bool sameGrid = prev.transform() == self.transform(); // else a coarser level: prev read where self's voxel is
    // only between grids a stack relates (a hostile transform could put the reads beyond int range)
    if (!sameGrid && levelFactor(self.transform(), prev.transform()) < 2 && levelFactor(prev.transform(), self.transform()) < 2)
        return std::nullopt;
    double sum = 0;
    uint64_t n = 0;
    for (auto it = self.cbeginValueOn(); it; ++it) {
        const Vec3s a = *it;
        const Vec3s b = sameGrid ? acc.getValue(it.getCoord())
                                 : tools::BoxSampler::sample(acc, prev.worldToIndex(self.indexToWorld(it.getCoord())));
        const double la = a.length(), lb = b.length();
        if (!(la > 0.5 && lb > 0.5)) continue;
        sum += std::acos(std::clamp(double(a.dot(b)) / (la * lb), -1.0, 1.0)) * 180.0 / M_PI;
        ++n;
    }
    if (!n) return std::nullopt;
    return sum / double(n);
}

/// Mean angle between consecutive normal levels, over voxels where both are non-zero: set on
/// each normal_level_i (i >= 1) whose level and level i-1 are both Vec3s grids.
void levelAngles(std::vector<GridFacts>& grids, const std::map<std::string, Vec3SGrid::Ptr>& levels)
{
    for (auto& f : grids) {
        if (f.name.rfind("normal_level_", 0) != 0) continue;
        char* end = nullptr;
        const long li = std::strtol(f.name.c_str() + 13, &end, 10);
        if (*end != '\0' || li < 1 || li > 1000000) continue; // not a level name exshade writes
        const int i = int(li);
        // both must be Vec3s grids: a grid of another type under a level's name is listed with its
        // facts but has no angle (and levels[] would hold no grid for it)
        const auto prev = levels.find("normal_level_" + std::to_string(i - 1)), self = levels.find(f.name);
        if (prev == levels.end() || self == levels.end() || !prev->second || !self->second) continue;
        if (const auto angle = meanAngle(*prev->second, *self->second)) f.angleToPrevious = angle;
    }
}

} // namespace

FileFacts describeFile(const std::string& path)
{
    FileFacts facts;
    facts.path = path;
    auto contents = exshade::io::readVdbFile(path);
    GridPtrVecPtr grids = contents.grids;
    const MetaMap::Ptr meta = contents.metadata;
    facts.isStack = bool((*meta)["exshade_format_version"]);
    if (facts.isStack && isPartitioned(*meta)) {
        // a partitioned stack reads as one: the grids its parts hold, merged
        const std::vector<Part> parts = partsOf(path, *meta);
        facts.parts = parts.size();
        std::vector<std::string> names;
        try {
            for (const auto& g : exshade::io::readVdbMetadata(partPath(path, parts[0])).summary.grids) names.push_back(g.name);
        } catch (const FileError& e) {
            throw FileError(path, "part 0 (" + parts[0].file + "): " + e.what());
        }
        grids = std::make_shared<GridPtrVec>(readMergedGrids(path, parts, names));
    }
    for (auto it = meta->beginMeta(); it != meta->endMeta(); ++it)
        if (!facts.parts || it->first.rfind("exshade_part_", 0) != 0) // each part's file and box: in `parts`
            facts.metadata[it->first] = metaText(*it->second);
    std::map<std::string, Vec3SGrid::Ptr> levels;
    for (const auto& g : *grids) facts.grids.push_back(gridFacts(g, levels));
    levelAngles(facts.grids, levels);
    const GridFacts* density = nullptr;
    for (const auto& g : facts.grids)
        if (g.name == "density") density = &g;
    for (auto& g : facts.grids)
        if (density && density->transform && g.transform) g.coarsening = levelFactor(*g.transform, *density->transform);
    return facts;
}

std::vector<std::string> checkStack(const FileFacts& facts, double tolerance)
{
    std::vector<std::string> problems;
    if (!facts.isStack) {
        problems.push_back("not an exshade stack (no exshade_format_version metadata)");
        return problems;
    }
    const int version = std::atoi(facts.metadata.at("exshade_format_version").c_str());
    if (version != kFormatVersion && version != 1)
        problems.push_back("format version " + std::to_string(version) + " is not known (this exshade reads 1 and " +
                           std::to_string(kFormatVersion) + ")");
    auto find = [&](const std::string& name) -> const GridFacts* {
        for (const auto& g : facts.grids)
            if (g.name == name) return &g;
        return nullptr;
    };
    const GridFacts* density = find("density");
    if (!density) problems.push_back("grid 'density' is missing");
    else {
        if (!density->isScalar || density->valueType != "float") problems.push_back("grid 'density' is not a float grid");
        if (density->gridClass != "fog volume") problems.push_back("grid 'density' is of class '" + density->gridClass + "', not fog volume");
        if (density->nanCount || density->infCount)
            problems.push_back("grid 'density' holds " + std::to_string(density->nanCount) + " NaN and " +
                               std::to_string(density->infCount) + " Inf values");
    }
    const int levels = facts.metadata.count("exshade_levels") ? std::atoi(facts.metadata.at("exshade_levels").c_str()) : 0;
    if (levels < 1) problems.push_back("exshade_levels is missing or < 1");
    // a level count beyond the file's grids names grids that cannot be there: one problem, not
    // one per missing level (a hostile count of 2^31 would cost minutes and gigabytes)
    const int listed = std::min({levels, int(facts.grids.size()), kMaxLevels});
    if (levels > kMaxLevels)
        problems.push_back("exshade_levels is " + std::to_string(levels) + ", more than the " +
                           std::to_string(kMaxLevels) + " a stack holds");
    else if (levels > listed)
        problems.push_back("exshade_levels is " + std::to_string(levels) + ", but the file holds only " +
                           std::to_string(facts.grids.size()) + " grids");
    // the gradient: always in format 1, on request (prep --gradient) in format 2
    const bool version1 = version == 1;
    std::vector<std::string> vectorGrids;
    if (version1 || find("gradient")) vectorGrids.push_back("gradient");
    for (int i = 0; i < listed; ++i) vectorGrids.push_back("normal_level_" + std::to_string(i));
    const auto dxf = density ? density->transform : nullptr;
    for (const auto& name : vectorGrids) {
        const GridFacts* g = find(name);
        if (!g) { problems.push_back("grid '" + name + "' is missing"); continue; }
        if (!g->isVector) { problems.push_back("grid '" + name + "' is not a Vec3s grid"); continue; }
        if (g->nanCount || g->infCount)
            problems.push_back("grid '" + name + "' holds " + std::to_string(g->nanCount) + " NaN and " +
                               std::to_string(g->infCount) + " Inf vectors");
        // levels 1.. may be on a power-of-two coarsening of the density's grid (format 2)
        const bool mayBeCoarse = !version1 && name != "gradient" && name != "normal_level_0";
        if (dxf && g->transform && !(*g->transform == *dxf) && !(mayBeCoarse && levelFactor(*g->transform, *dxf) > 1))
            problems.push_back("grid '" + name + "' has a transform other than the density's" +
                               (mayBeCoarse ? " or a power-of-two coarsening of it" : ""));
        if (name != "gradient" && g->activeVoxels > g->zeroVectors &&
            (g->minNonZeroLength < 1.0 - tolerance || g->values.max > 1.0 + tolerance)) {
            std::ostringstream os;
            os << "grid '" << name << "' holds non-unit normals (lengths " << g->minNonZeroLength << " .. "
               << g->values.max << ", tolerance " << tolerance << ")";
            problems.push_back(os.str());
        }
    }
    return problems;
}

} // namespace exshade::stack
