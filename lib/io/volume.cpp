#include "io/volume.h"
#include "common/error.h"
#include "common/names.h"
#include "io/slices.h"
#include "io/vdb_file.h"
#include <openvdb/tools/Dense.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace exshade::io {

namespace {
bool endsWith(const std::string& s, const std::string& suffix)
{
    if (s.size() < suffix.size()) return false;
    return std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                      [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}
} // namespace

openvdb::math::Transform::Ptr spacingTransform(double sx, double sy, double sz, const std::string& source)
{
    const double m[3][4] = {{sx, 0, 0, 0}, {0, sy, 0, 0}, {0, 0, sz, 0}};
    return affineTransform(m, source, "the voxel spacing");
}

namespace {
constexpr NameTable<RawType, 10> kRawTypes{{{RawType::U8, "u8"}, {RawType::I8, "i8"}, {RawType::U16, "u16"},
                                            {RawType::I16, "i16"}, {RawType::U32, "u32"}, {RawType::I32, "i32"},
                                            {RawType::U64, "u64"}, {RawType::I64, "i64"}, {RawType::F32, "f32"},
                                            {RawType::F64, "f64"}}};
} // namespace

RawType parseRawType(const std::string& name) { return parseName(kRawTypes, name, "--type", "voxel type"); }
std::string rawTypeName(RawType t) { return nameOf(kRawTypes, t); }
std::string rawTypeNames() { return namesOf(kRawTypes); }

size_t rawTypeSize(RawType t)
{
    switch (t) {
    case RawType::U8: case RawType::I8: return 1;
    case RawType::U16: case RawType::I16: return 2;
    case RawType::U32: case RawType::I32: case RawType::F32: return 4;
    case RawType::U64: case RawType::I64: case RawType::F64: return 8;
    }
    return 1;
}

openvdb::FloatGrid::Ptr gridFromDense(const float* values, const std::array<int, 3>& dims,
                                      const std::array<double, 3>& spacing,
                                      const std::string& source)
{
    return gridFromDense(values, dims, spacingTransform(spacing[0], spacing[1], spacing[2], source), source);
}

openvdb::FloatGrid::Ptr gridFromDense(const float* values, const std::array<int, 3>& dims,
                                      openvdb::math::Transform::Ptr transform, const std::string& source)
{
    const size_t n = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]);
    const ValueRange mm = valueRange(values, n);
    if (mm.nonFinite) {
        std::ostringstream os;
        os << mm.nonFinite << " voxel(s) are NaN or Inf; exshade needs finite values";
        throw FileError(source, os.str());
    }
    const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(dims[0] - 1, dims[1] - 1, dims[2] - 1));
    openvdb::tools::Dense<const float, openvdb::tools::LayoutXYZ> dense(box, values);
    auto grid = openvdb::FloatGrid::create(mm.lo);
    openvdb::tools::copyFromDense(dense, *grid, /*tolerance=*/0.0f);
    grid->setTransform(transform);
    grid->setName("density");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    return grid;
}

Volume readVdb(const std::string& path, const std::string& gridName)
{
    const VdbContents contents = readVdbFile(path);
    const openvdb::GridPtrVecPtr grids = contents.grids;
    openvdb::GridBase::Ptr chosen;
    std::string names;
    for (const auto& g : *grids) {
        names += (names.empty() ? "" : ", ") + g->getName() + " (" + g->valueType() + ")";
        if (gridName.empty() ? (!chosen && g->isType<openvdb::FloatGrid>()) : g->getName() == gridName)
            if (!chosen) chosen = g;
    }
    if (!chosen) {
        if (gridName.empty())
            throw FileError(path, "holds no float grid (grids: " + (names.empty() ? "none" : names) + ")");
        throw FileError(path, "has no grid named '" + gridName + "' (grids: " + (names.empty() ? "none" : names) + ")");
    }
    auto grid = openvdb::GridBase::grid<openvdb::FloatGrid>(chosen);
    if (!grid)
        throw FileError(path, "grid '" + chosen->getName() + "' is of type " + chosen->valueType() +
                                  ", not a float grid");
    requireRepresentable(grid->transform(), path, grid->getName());
    // NaN / Inf anywhere in the active values (or the background) is refused.
    if (!std::isfinite(grid->background()))
        throw FileError(path, "grid '" + grid->getName() + "' has a non-finite background");
    size_t bad = 0;
    for (auto it = grid->cbeginValueOn(); it; ++it)
        if (!std::isfinite(*it)) ++bad;
    if (bad)
        throw FileError(path, "grid '" + grid->getName() + "': " + std::to_string(bad) +
                                  " active value(s) are NaN or Inf; exshade needs finite values");
    // the grid was read for us alone: convert and rename it in place, no copy
    if (grid->getGridClass() == openvdb::GRID_LEVEL_SET) openvdb::tools::sdfToFogVolume(*grid);
    grid->setName("density");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    Volume v;
    v.density = grid;
    v.source = path;
    v.format = "vdb";
    v.frameSource = "transform";
    // a .vdb says nothing of anatomy unless it is an exshade stack that recorded its frame
    v.frame = Frame::None;
    if (contents.metadata)
        if (auto f = contents.metadata->getMetadata<openvdb::StringMetadata>("exshade_frame")) {
            v.frame = parseFrame(f->value());
            if (auto u = contents.metadata->getMetadata<openvdb::Vec3DMetadata>("exshade_up"))
                v.up = {u->value()[0], u->value()[1], u->value()[2]};
        }
    return v;
}

void checkOptionsApply(const std::string& path, const std::string& format, const ImportOptions& o)
{
    // an option that does not apply to the input is a usage error, never silently ignored
    if (format != "vdb" && !o.grid.empty())
        throw UsageError("--grid applies to .vdb input only, not to " + path + " (" + format + ")");
    if (format != "raw") {
        if (o.type) throw UsageError("--type applies to raw input (with --dims) only, not to " + path + " (" + format + ")");
        if (o.offset) throw UsageError("--offset applies to raw input (with --dims) only, not to " + path + " (" + format + ")");
        if (o.bigEndian) throw UsageError("--endian applies to raw input (with --dims) only, not to " + path + " (" + format + ")");
        if (o.up) throw UsageError("--up applies to raw input (with --dims) only, not to " + path + " (" + format + ")");
    }
    if (format == "vdb" && o.spacingGiven)
        throw UsageError("--spacing applies to raw, NIfTI and NRRD input, not to .vdb (its transform is kept)");
    if (format == "vdb" && o.dims) throw UsageError("--dims makes the input raw; it does not apply to .vdb " + path);
}

const std::vector<Reader>& readers()
{
    static const std::vector<Reader> table{
        {"vdb", {".vdb"}, "OpenVDB: the float grid named by --grid (default: the first)",
         [](const std::string& p, const ImportOptions& o) { return readVdb(p, o.grid); }},
        {"nifti", {".nii", ".nii.gz"}, "NIfTI-1, gzip or not",
         [](const std::string& p, const ImportOptions&) { return readNifti(p); }},
        {"nrrd", {".nrrd", ".nhdr"}, "NRRD (teem), any encoding teem reads",
         [](const std::string& p, const ImportOptions&) { return readNrrd(p); }},
        {"raw", {}, "headerless voxels, with --dims (and --type, --offset, --endian, --up)",
         [](const std::string& p, const ImportOptions& o) { return readRaw(p, o); }},
    };
    return table;
}

std::string inputFormatsText()
{
    std::string s;
    for (const auto& r : readers())
        for (const auto& e : r.extensions) s += (s.empty() ? "" : ", ") + e;
    return s + ", or raw with --dims";
}

std::string inputFormat(const std::string& path, const ImportOptions& options)
{
    if (options.dims && !endsWith(path, ".vdb")) return "raw";
    for (const auto& r : readers())
        for (const auto& e : r.extensions)
            if (endsWith(path, e)) return r.format;
    throw FileError(path, "unknown format: expected " + inputFormatsText());
}

Volume importVolume(const std::string& path, const ImportOptions& options)
{
    const std::string format = inputFormat(path, options);
    checkOptionsApply(path, format, options);
    Volume v;
    for (const auto& r : readers())
        if (r.format == format) v = r.read(path, options);
    if (options.spacingGiven) {
        // keep the axis directions and the origin; replace the length of each index step
        v.density->setTransform(withSpacing(v.density->transform(),
                                            openvdb::Vec3d(options.spacing[0], options.spacing[1], options.spacing[2]), path));
        v.frameSource += " with --spacing";
    }
    requireRepresentable(v.density->transform(), path);
    if (v.density->activeVoxelCount() == 0 && v.density->background() == 0.0f)
        throw FileError(path, "holds no voxel with a value above the background");
    applyValueTransform(v, options);
    return v;
}

void applyValueTransform(Volume& volume, const ImportOptions& options)
{
    if (!options.window && !options.percentiles) return;
    auto& grid = *volume.density;
    double lo, hi;
    std::ostringstream note;
    if (options.window) {
        lo = (*options.window)[0];
        hi = (*options.window)[1];
        note << "window " << lo << "," << hi;
    } else {
        std::vector<float> vals;
        vals.reserve(grid.activeVoxelCount());
        for (auto it = grid.cbeginValueOn(); it; ++it) {
            const auto count = it.getVoxelCount();
            for (openvdb::Index64 i = 0; i < count; ++i) vals.push_back(*it);
        }
        if (vals.empty()) throw FileError(volume.source, "no active voxels to take percentiles of");
        auto pick = [&](double p) {
            const size_t k = std::min(vals.size() - 1, size_t(p / 100.0 * double(vals.size() - 1) + 0.5));
            std::nth_element(vals.begin(), vals.begin() + k, vals.end());
            return double(vals[k]);
        };
        lo = pick((*options.percentiles)[0]);
        hi = pick((*options.percentiles)[1]);
        note << "percentile " << (*options.percentiles)[0] << "," << (*options.percentiles)[1]
             << " -> " << lo << "," << hi;
    }
    if (!(hi > lo)) throw UsageError("value window is empty: " + note.str());
    const float flo = float(lo), scale = float(1.0 / (hi - lo));
    auto map = [&](float v) { return std::clamp((v - flo) * scale, 0.0f, 1.0f); };
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid.tree());
    leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        for (auto* p = leaf.buffer().data(), *e = p + leaf.SIZE; p != e; ++p) *p = map(*p);
    });
    for (auto it = grid.tree().beginValueAll(); it; ++it)
        if (!it.isVoxelValue()) it.setValue(map(*it));
    grid.tree().root().setBackground(map(grid.background()), /*updateChildNodes=*/false);
    volume.valueTransform = note.str();
}

} // namespace exshade::io
