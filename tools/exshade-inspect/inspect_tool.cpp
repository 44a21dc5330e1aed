// exshade/tools/exshade-inspect/inspect_tool.cpp — exshade-inspect: what a stack or any .vdb holds
// (a superset of vdb_print -l -m), a check of a stack, its facts as JSON (docs/INSPECT_JSON.md), and
// slices drawn as PNG. Several files in one call.
#include "tools/exshade-inspect/inspect_tool.h"
#include "common/error.h"
#include "common/parse.h"
#include "common/progress.h"
#include "common/tool.h"
#include "image/image_io.h"
#include "io/vdb_file.h"
#include "stack/inspect.h"
#include "stack/parts.h"
#include <nlohmann/json.hpp>
#include <openvdb/io/File.h>
#include <cstdio>

namespace exshade::tools::inspect {

using nlohmann::json;

cli::CommandLine commandLine(Cli& c)
{
    cli::CommandLine cl("exshade-inspect", "exshade-inspect FILE... [options]",
        "Shows what each .vdb holds: every grid's type, class, voxel size, bounds, active voxels, leaves,\n"
        "tiles, memory, value statistics and histogram; for vector grids the length statistics and the\n"
        "zero/NaN/Inf counts; for exshade stacks each level's filter and sigma and the mean angle between\n"
        "consecutive normal levels.");
    cl.section("options");
    cl.flag("--check", "validate stacks: every level present, one transform, unit normals, no NaN/Inf, density a fog "
                       "volume, a known format version",
            c.check);
    cl.number("--tolerance", "T", "unit-length tolerance for --check", c.tolerance, 0.0, 1.0);
    cl.flag("--json", "print the facts as JSON (schema: docs/INSPECT_JSON.md)", c.asJson);
    cl.flag("--no-histogram", "leave the text histograms out", [&c] { c.histogram = false; });
    cl.text("--slice", "GRID:AXIS:I", "draw slice I across AXIS (x|y|z) of GRID (normals as RGB, scalars through a "
                                      "colour map); needs -o and one FILE",
            c.slice);
    cl.text("-o,--output", "FILE.png", "where --slice writes", c.output);
    cl.helpFlag("-h,--help", "this text");
    cl.footer("exit status: 0 all files read (and checked fine), 1 a file failed, 2 bad usage\n");
    return cl;
}

Cli parse(int argc, char** argv)
{
    Cli c;
    auto cl = commandLine(c);
    if (!cl.parse(argc, argv, c.files)) {
        c.help = cl.help();
        return c;
    }
    if (c.files.empty()) throw UsageError("no file given (see --help)");
    if (!c.slice.empty() && (c.output.empty() || c.files.size() != 1))
        throw UsageError("--slice needs exactly one FILE and -o SLICE.png");
    if (c.slice.empty() && !c.output.empty()) throw UsageError("-o is for --slice");
    return c;
}

namespace {

json statsJson(const stack::Stats& s)
{
    json p = json::object();
    for (const auto& [k, v] : s.percentiles) p[std::to_string(k)] = v;
    return {{"min", s.min}, {"max", s.max}, {"mean", s.mean}, {"stddev", s.stddev}, {"percentiles", p}, {"histogram", s.histogram}};
}

json factsJson(const stack::FileFacts& f)
{
    json grids = json::array();
    for (const auto& g : f.grids) {
        json j = {{"name", g.name}, {"value_type", g.valueType}, {"class", g.gridClass}, {"vector_type", g.vectorType},
                  {"voxel_size", {g.voxelSize[0], g.voxelSize[1], g.voxelSize[2]}},
                  {"index_bbox", g.indexBox.empty() ? json(nullptr) : json{{g.indexBox.min()[0], g.indexBox.min()[1], g.indexBox.min()[2]},
                                                                             {g.indexBox.max()[0], g.indexBox.max()[1], g.indexBox.max()[2]}}},
                  {"world_bbox", {{g.worldMin[0], g.worldMin[1], g.worldMin[2]}, {g.worldMax[0], g.worldMax[1], g.worldMax[2]}}},
                  {"active_voxels", g.activeVoxels}, {"leaves", g.leaves}, {"tiles", g.tiles},
                  {"memory_bytes", g.memory}, {"dense_bytes", g.denseBytes},
                  {"coarsening", g.coarsening}, {"half_on_disk", g.savedAsHalf},
                  {"bytes_per_active_voxel", g.activeVoxels ? double(g.memory) / double(g.activeVoxels) : 0.0},
                  {"metadata", g.metadata}};
        if (g.isScalar) j["values"] = statsJson(g.values);
        if (g.isVector) {
            j["lengths"] = statsJson(g.values);
            j["zero_vectors"] = g.zeroVectors;
            j["min_nonzero_length"] = g.minNonZeroLength;
        }
        j["nan"] = g.nanCount;
        j["inf"] = g.infCount;
        j["angle_to_previous_level_deg"] = g.angleToPrevious ? json(*g.angleToPrevious) : json(nullptr);
        grids.push_back(j);
    }
    return {{"path", f.path}, {"is_stack", f.isStack}, {"parts", f.parts}, {"metadata", f.metadata}, {"grids", grids}};
}

void printStats(const char* what, const stack::Stats& s, bool histogram)
{
    std::printf("    %s min %.6g  max %.6g  mean %.6g  std %.6g\n", what, s.min, s.max, s.mean, s.stddev);
    if (!s.percentiles.empty()) {
        std::printf("    percentiles");
        for (const auto& [k, v] : s.percentiles) std::printf("  p%d %.6g", k, v);
        std::printf("\n");
    }
    if (histogram && !s.histogram.empty()) {
        uint64_t top = 1;
        for (auto c : s.histogram) top = std::max(top, c);
        const double w = (s.max - s.min) / 20.0;
        for (size_t i = 0; i < s.histogram.size(); ++i) {
            const int bar = int(40.0 * double(s.histogram[i]) / double(top) + 0.5);
            std::printf("      [%10.4g, %10.4g) %-40s %llu\n", s.min + i * w, s.min + (i + 1) * w,
                        std::string(bar, '#').c_str(), (unsigned long long)s.histogram[i]);
        }
    }
}

void printFacts(const stack::FileFacts& f, bool histogram)
{
    std::printf("%s: %s, %zu grid(s)\n", f.path.c_str(), f.isStack ? "exshade stack" : "OpenVDB file", f.grids.size());
    if (f.parts) std::printf("  partitioned: %zu parts in %s/, read as one\n", f.parts, stack::partsFolderName(f.path).c_str());
    for (const auto& [k, v] : f.metadata) std::printf("  %s: %s\n", k.c_str(), v.c_str());
    for (const auto& g : f.grids) {
        std::printf("  %s  %s  class %s", g.name.c_str(), g.valueType.c_str(), g.gridClass.c_str());
        if (g.isVector) std::printf("  vector type %s", g.vectorType.c_str());
        std::printf("\n    voxel size %g x %g x %g", g.voxelSize[0], g.voxelSize[1], g.voxelSize[2]);
        if (g.coarsening > 1) std::printf(" (the density's grid, %dx coarser)", g.coarsening);
        std::printf("%s\n", g.savedAsHalf ? "; half precision on disk" : "");
        if (!g.indexBox.empty())
            std::printf("    index bbox [%d,%d,%d]..[%d,%d,%d]  world bbox [%g,%g,%g]..[%g,%g,%g]\n", g.indexBox.min()[0],
                        g.indexBox.min()[1], g.indexBox.min()[2], g.indexBox.max()[0], g.indexBox.max()[1], g.indexBox.max()[2],
                        g.worldMin[0], g.worldMin[1], g.worldMin[2], g.worldMax[0], g.worldMax[1], g.worldMax[2]);
        std::printf("    active %llu voxels, %llu leaves, %llu tiles\n", (unsigned long long)g.activeVoxels,
                    (unsigned long long)g.leaves, (unsigned long long)g.tiles);
        std::printf("    memory %s, %.1f bytes per active voxel", formatBytes(double(g.memory)).c_str(),
                    g.activeVoxels ? double(g.memory) / double(g.activeVoxels) : 0.0);
        if (g.denseBytes) std::printf(" (a dense grid of the same box: %s, %.1fx)", formatBytes(double(g.denseBytes)).c_str(),
                                      double(g.denseBytes) / std::max(1.0, double(g.memory)));
        std::printf("\n");
        for (const auto& [k, v] : g.metadata) std::printf("    %s: %s\n", k.c_str(), v.c_str());
        if (g.isScalar) printStats("values", g.values, histogram);
        if (g.isVector) {
            printStats("length", g.values, histogram);
            std::printf("    zero %llu, NaN %llu, Inf %llu vectors; shortest non-zero %.6g\n", (unsigned long long)g.zeroVectors,
                        (unsigned long long)g.nanCount, (unsigned long long)g.infCount, g.minNonZeroLength);
        } else if (g.nanCount || g.infCount) {
            std::printf("    NaN %llu, Inf %llu values\n", (unsigned long long)g.nanCount, (unsigned long long)g.infCount);
        }
        if (g.angleToPrevious) std::printf("    mean angle to the previous level %.2f degrees\n", *g.angleToPrevious);
    }
}

int slice(const Cli& c)
{
    // GRID:AXIS:INDEX, the grid name may itself hold ':' — split from the right
    const auto p2 = c.slice.rfind(':');
    const auto p1 = p2 == std::string::npos ? std::string::npos : c.slice.rfind(':', p2 - 1);
    if (p1 == std::string::npos) throw UsageError("--slice: expected GRID:AXIS:INDEX, not '" + c.slice + "'");
    const std::string name = c.slice.substr(0, p1), axisName = c.slice.substr(p1 + 1, p2 - p1 - 1);
    const int axis = axisName == "x" ? 0 : axisName == "y" ? 1 : axisName == "z" ? 2 : -1;
    if (axis < 0) throw UsageError("--slice: AXIS must be x, y or z, not '" + axisName + "'");
    const int index = int(parseInt("--slice", c.slice.substr(p2 + 1), -(1 << 30), 1 << 30));
    openvdb::GridBase::Ptr grid;
    io::checkVdbFile(c.files[0]);
    const auto meta = io::readVdbMetadata(c.files[0]).metadata;
    if (meta && (*meta)["exshade_format_version"] && stack::isPartitioned(*meta)) {
        // a partitioned stack: the grid its parts hold, merged
        grid = stack::readMergedGrids(c.files[0], stack::partsOf(c.files[0], *meta), {name}, {name})[0];
    } else {
        try {
            openvdb::io::File file(c.files[0]);
            file.open(false);
            if (file.hasGrid(name)) grid = file.readGrid(name);
            file.close();
        } catch (const std::exception& e) {
            throw FileError(c.files[0], std::string("cannot read as OpenVDB: ") + e.what());
        }
    }
    if (!grid) throw FileError(c.files[0], "has no grid named '" + name + "'");
    image::writeSlice(c.output, *grid, axis, index);
    return 0;
}

} // namespace

int run(const Cli& cli)
{
    if (!cli.help.empty()) { std::fputs(cli.help.c_str(), stdout); return 0; }
    openvdb::initialize();
    if (!cli.slice.empty()) return slice(cli);
    int status = 0;
    json all = json::array();
    for (const auto& path : cli.files) {
        try {
            const auto facts = stack::describeFile(path);
            std::vector<std::string> problems;
            if (cli.check) problems = stack::checkStack(facts, cli.tolerance);
            if (cli.asJson) {
                auto j = factsJson(facts);
                j["ok"] = true;
                if (cli.check) j["problems"] = problems;
                all.push_back(j);
            } else {
                printFacts(facts, cli.histogram);
                if (cli.check) {
                    if (problems.empty()) std::printf("  check: ok\n");
                    for (const auto& p : problems) std::printf("  check: problem: %s\n", p.c_str());
                }
            }
            if (!problems.empty()) {
                status = 1;
                for (const auto& p : problems) std::fprintf(stderr, "exshade-inspect: %s: %s\n", path.c_str(), p.c_str());
            }
        } catch (const std::exception& e) {
            std::fprintf(stderr, "exshade-inspect: error: %s\n", e.what());
            if (cli.asJson) all.push_back({{"path", path}, {"ok", false}, {"error", e.what()}});
            status = 1;
        }
        std::fflush(stdout);
    }
    if (cli.asJson) std::printf("%s\n", json({{"exshade_inspect_version", 1}, {"files", all}}).dump(2).c_str());
    return status;
}

int run(int argc, char** argv)
{
    return run(parse(argc, argv));
}

} // namespace exshade::tools::inspect
