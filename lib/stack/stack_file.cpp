#include "stack/stack_file.h"
#include "common/error.h"
#include "io/vdb_file.h"
#include "io/vdb_write.h"
#include "stack/parts.h"
#include <algorithm>
#include <cctype>
#include <openvdb/io/File.h>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <unistd.h>

namespace exshade::stack {

using namespace openvdb;

namespace {

std::string joinDoubles(const std::vector<double>& v)
{
    std::ostringstream os;
    os.precision(17);
    for (size_t i = 0; i < v.size(); ++i) os << (i ? "," : "") << v[i];
    return os.str();
}

/// A comma-separated list of finite, non-negative numbers (exshade_level_sigmas); anything else
/// is a FileError naming the file and the key.
std::vector<double> splitDoubles(const std::string& path, const char* key, const std::string& s)
{
    std::vector<double> v;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (item.empty()) continue;
        errno = 0;
        char* end = nullptr;
        const double x = std::strtod(item.c_str(), &end);
        if (end == item.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(x) || x < 0.0)
            throw FileError(path, std::string(key) + " holds '" + item.substr(0, 32) + "', not a finite number >= 0");
        v.push_back(x);
    }
    return v;
}

template<typename T, typename M>
T metaOr(const MetaMap& m, const std::string& key, T fallback)
{
    auto p = m.getMetadata<M>(key);
    return p ? T(p->value()) : fallback;
}

} // namespace

MetaMap stackMetadata(const StackInfo& in, int levels)
{
    MetaMap meta;
    meta.insertMeta("exshade_format_version", Int32Metadata(in.formatVersion));
    meta.insertMeta("exshade_estimator", StringMetadata(in.estimator));
    meta.insertMeta("exshade_filter", StringMetadata(in.filter));
    meta.insertMeta("exshade_levels", Int32Metadata(levels));
    meta.insertMeta("exshade_scale", DoubleMetadata(in.scale));
    meta.insertMeta("exshade_range_sigma", DoubleMetadata(in.rangeSigma));
    meta.insertMeta("exshade_density_sigma", DoubleMetadata(in.densitySigma));
    meta.insertMeta("exshade_dense_taps", BoolMetadata(in.denseTaps));
    meta.insertMeta("exshade_level_sigmas", StringMetadata(joinDoubles(in.levelSigmas)));
    meta.insertMeta("exshade_source", StringMetadata(in.source));
    meta.insertMeta("exshade_tool_version", StringMetadata(in.toolVersion));
    meta.insertMeta("exshade_command_line", StringMetadata(in.commandLine));
    meta.insertMeta("exshade_value_transform", StringMetadata(in.valueTransform));
    meta.insertMeta("exshade_threshold_rule", StringMetadata(in.thresholdRule));
    meta.insertMeta("exshade_threshold_lo", DoubleMetadata(in.thresholdLo));
    meta.insertMeta("exshade_threshold_hi", DoubleMetadata(in.thresholdHi));
    meta.insertMeta("exshade_value_min", DoubleMetadata(in.valueMin));
    meta.insertMeta("exshade_value_max", DoubleMetadata(in.valueMax));
    meta.insertMeta("exshade_value_otsu", DoubleMetadata(in.otsu));
    meta.insertMeta("exshade_visible_p01", DoubleMetadata(in.p01));
    meta.insertMeta("exshade_visible_p50", DoubleMetadata(in.p50));
    meta.insertMeta("exshade_visible_p99", DoubleMetadata(in.p99));
    meta.insertMeta("exshade_up", Vec3DMetadata(Vec3d(in.up[0], in.up[1], in.up[2])));
    meta.insertMeta("exshade_half", BoolMetadata(in.half));
    meta.insertMeta("exshade_half_normals", BoolMetadata(in.half || in.halfNormals));
    meta.insertMeta("exshade_frame", StringMetadata(in.frame));
    meta.insertMeta("exshade_frame_source", StringMetadata(in.frameSource));
    return meta;
}

void writeStack(const std::string& path, const Stack& s, const MetaMap& extra)
{
    const StackInfo& in = s.info;
    MetaMap meta = stackMetadata(in, int(s.levels.size()));
    for (auto it = extra.beginMeta(); it != extra.endMeta(); ++it) meta.insertMeta(it->first, *it->second);
    GridCPtrVec grids;
    auto add = [&](GridBase::Ptr g, const std::string& what, double sigma, bool half) {
        if (!g) throw Error("writeStack: " + what + " is missing");
        g->setSaveFloatAsHalf(half);
        g->insertMeta("exshade_grid", StringMetadata(what));
        if (sigma >= 0) g->insertMeta("exshade_sigma", DoubleMetadata(sigma));
        grids.push_back(g);
    };
    add(s.density, "density", -1, in.half);
    if (s.gradient) add(s.gradient, "gradient " + in.estimator, -1, in.half); // on request only (prep --gradient)
    for (size_t i = 0; i < s.levels.size(); ++i) {
        s.levels[i]->insertMeta("exshade_filter", StringMetadata(i == 0 ? "none" : in.filter));
        add(s.levels[i], "normal level " + std::to_string(i),
            i < in.levelSigmas.size() ? in.levelSigmas[i] : 0.0, in.half || in.halfNormals);
    }
    io::writeVdbAtomically(path, grids, meta);
}

bool isStackFile(const std::string& path)
{
    try {
        const auto meta = exshade::io::readVdbMetadata(path).metadata;
        return meta && (*meta)["exshade_format_version"];
    } catch (...) {
        return false;
    }
}

namespace {
bool hasVdbExtension(const std::string& path)
{
    if (path.size() < 4) return false;
    std::string ext = path.substr(path.size() - 4);
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".vdb"; // as io::inputFormat: any case
}

std::optional<Stack> readStackFromVdb(const std::string& path, const StackReadOptions& options);
} // namespace

Stack readStack(const std::string& path, const StackReadOptions& options)
{
    if (auto s = readStackFromVdb(path, options)) return std::move(*s);
    throw FileError(path, "is not an exshade stack (no exshade_format_version)");
}

std::optional<Stack> readStackIfStack(const std::string& path, const StackReadOptions& options)
{
    if (!hasVdbExtension(path)) return std::nullopt;
    return readStackFromVdb(path, options);
}

StackInfo readStackInfo(const std::string& path, const MetaMap& meta)
{
    StackInfo in;
    const StackInfo defaults;
    in.formatVersion = metaOr<int, Int32Metadata>(meta, "exshade_format_version", 0);
    // version 1: every grid on the density's transform, the gradient always there
    if (in.formatVersion != kFormatVersion && in.formatVersion != 1)
        throw FileError(path, "stack format version " + std::to_string(in.formatVersion) +
                                  " is not supported (this exshade reads versions 1 and " +
                                  std::to_string(kFormatVersion) + "; re-make the stack with exshade-prep)");
    in.estimator = metaOr<std::string, StringMetadata>(meta, "exshade_estimator", "");
    in.filter = metaOr<std::string, StringMetadata>(meta, "exshade_filter", "");
    in.scale = metaOr<double, DoubleMetadata>(meta, "exshade_scale", defaults.scale);
    in.rangeSigma = metaOr<double, DoubleMetadata>(meta, "exshade_range_sigma", defaults.rangeSigma);
    in.densitySigma = metaOr<double, DoubleMetadata>(meta, "exshade_density_sigma", defaults.densitySigma);
    in.denseTaps = metaOr<bool, BoolMetadata>(meta, "exshade_dense_taps", false); // older stacks: sparse
    in.levelSigmas = splitDoubles(path, "exshade_level_sigmas",
                                  metaOr<std::string, StringMetadata>(meta, "exshade_level_sigmas", ""));
    in.source = metaOr<std::string, StringMetadata>(meta, "exshade_source", "");
    in.toolVersion = metaOr<std::string, StringMetadata>(meta, "exshade_tool_version", "");
    in.commandLine = metaOr<std::string, StringMetadata>(meta, "exshade_command_line", "");
    in.valueTransform = metaOr<std::string, StringMetadata>(meta, "exshade_value_transform", "none");
    in.thresholdRule = metaOr<std::string, StringMetadata>(meta, "exshade_threshold_rule", "");
    in.thresholdLo = metaOr<double, DoubleMetadata>(meta, "exshade_threshold_lo", 0);
    in.thresholdHi = metaOr<double, DoubleMetadata>(meta, "exshade_threshold_hi", 0);
    in.valueMin = metaOr<double, DoubleMetadata>(meta, "exshade_value_min", 0);
    in.valueMax = metaOr<double, DoubleMetadata>(meta, "exshade_value_max", 0);
    in.otsu = metaOr<double, DoubleMetadata>(meta, "exshade_value_otsu", 0);
    in.p01 = metaOr<double, DoubleMetadata>(meta, "exshade_visible_p01", 0);
    in.p50 = metaOr<double, DoubleMetadata>(meta, "exshade_visible_p50", 0);
    in.p99 = metaOr<double, DoubleMetadata>(meta, "exshade_visible_p99", 0);
    in.half = metaOr<bool, BoolMetadata>(meta, "exshade_half", false);
    in.halfNormals = metaOr<bool, BoolMetadata>(meta, "exshade_half_normals", in.half);
    const Vec3d up = metaOr<Vec3d, Vec3DMetadata>(meta, "exshade_up", Vec3d(0, 1, 0));
    in.up = {up[0], up[1], up[2]};
    // every number the renderer and inspect compute with must be finite (a NaN threshold would
    // make a NaN transfer function, a NaN up a NaN camera)
    const std::pair<const char*, double> numbers[] = {
        {"exshade_scale", in.scale}, {"exshade_range_sigma", in.rangeSigma}, {"exshade_density_sigma", in.densitySigma},
        {"exshade_threshold_lo", in.thresholdLo}, {"exshade_threshold_hi", in.thresholdHi},
        {"exshade_value_min", in.valueMin}, {"exshade_value_max", in.valueMax}, {"exshade_value_otsu", in.otsu},
        {"exshade_visible_p01", in.p01}, {"exshade_visible_p50", in.p50}, {"exshade_visible_p99", in.p99},
        {"exshade_up", up[0]}, {"exshade_up", up[1]}, {"exshade_up", up[2]}};
    for (const auto& [key, value] : numbers)
        if (!std::isfinite(value)) throw FileError(path, std::string(key) + " is not a finite number");
    if (!(up.length() > 0.0)) throw FileError(path, "exshade_up is the zero vector");
    in.frame = metaOr<std::string, StringMetadata>(meta, "exshade_frame", defaults.frame);
    if (in.frame != "RAS" && in.frame != "none")
        throw FileError(path, "exshade_frame is '" + in.frame + "' (expected RAS or none)");
    in.frameSource = metaOr<std::string, StringMetadata>(meta, "exshade_frame_source", "");
    return in;
}

int stackLevelCount(const std::string& path, const MetaMap& meta)
{
    const int nlevels = metaOr<int, Int32Metadata>(meta, "exshade_levels", 0);
    if (nlevels < 1) throw FileError(path, "exshade_levels is missing or < 1");
    if (nlevels > kMaxLevels)
        throw FileError(path, "exshade_levels is " + std::to_string(nlevels) + ", more than the " +
                                  std::to_string(kMaxLevels) + " a stack holds");
    return nlevels;
}

namespace {

/// The stack's grids from `grids`, read in `names` order (density, the gradient when `gradient`
/// and it is there, the levels), each checked for its type.
void assemble(const std::string& path, Stack& s, const GridPtrVec& grids, const std::vector<std::string>& names,
              bool gradient, int nlevels)
{
    size_t k = 0;
    s.density = GridBase::grid<FloatGrid>(grids[k++]);
    if (!s.density) throw FileError(path, "grid 'density' is not a float grid");
    if (gradient) {
        s.gradient = GridBase::grid<Vec3SGrid>(grids[k]);
        if (grids[k++] && !s.gradient) throw FileError(path, "grid 'gradient' is not a Vec3s grid");
    }
    for (int i = 0; i < nlevels; ++i, ++k) {
        auto g = GridBase::grid<Vec3SGrid>(grids[k]);
        if (!g) throw FileError(path, "grid '" + names[k] + "' is not a Vec3s grid");
        s.levels.push_back(g);
    }
}

/// A manifest's stack: its parts' grids, each clipped to its owned box, merged (a gradient only
/// where the parts have one).
Stack readPartitioned(const std::string& path, const MetaMap& meta, Stack s, int nlevels, const StackReadOptions& options)
{
    if (s.info.formatVersion == 1) throw FileError(path, "a stack of format 1 cannot be partitioned");
    const std::vector<Part> parts = partsOf(path, meta);
    std::vector<std::string> names{"density"};
    if (options.gradient) names.push_back("gradient");
    for (int i = 0; i < nlevels; ++i) names.push_back("normal_level_" + std::to_string(i));
    assemble(path, s, readMergedGrids(path, parts, names, {"gradient"}), names, options.gradient, nlevels);
    return s;
}

std::optional<Stack> readStackFromVdb(const std::string& path, const StackReadOptions& options)
{
    const auto contents = exshade::io::readVdbMetadata(path);
    const MetaMap::Ptr meta = contents.metadata;
    if (!meta || !(*meta)["exshade_format_version"]) return std::nullopt;
    Stack s;
    s.info = readStackInfo(path, *meta);
    const int nlevels = stackLevelCount(path, *meta);
    if (isPartitioned(*meta)) return readPartitioned(path, *meta, std::move(s), nlevels, options);

    std::vector<std::string> names{"density"};
    const auto& listed = contents.summary.grids;
    const bool hasGradient = std::any_of(listed.begin(), listed.end(), [](const auto& g) { return g.name == "gradient"; });
    if (options.gradient && !hasGradient && s.info.formatVersion == 1)
        throw FileError(path, "grid 'gradient' is missing (a format-1 stack always holds one)");
    const bool readGradient = options.gradient && hasGradient; // a version-2 stack has one on request only
    if (readGradient) names.push_back("gradient");
    for (int i = 0; i < nlevels; ++i) {
        names.push_back("normal_level_" + std::to_string(i));
        if (std::none_of(listed.begin(), listed.end(), [&](const auto& g) { return g.name == names.back(); }))
            throw FileError(path, "grid '" + names.back() + "' is missing (exshade_levels is " + std::to_string(nlevels) + ")");
    }
    assemble(path, s, exshade::io::readVdbGrids(path, names), names, readGradient, nlevels);
    return s;
}
} // namespace

} // namespace exshade::stack
