#include "stack/parts.h"
#include "common/error.h"
#include "io/vdb_file.h"
#include "io/vdb_write.h"
#include "stack/cascade.h"
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace exshade::stack {

using namespace openvdb;
namespace fs = std::filesystem;

namespace {

std::string key(int i, const char* what) { return "exshade_part_" + std::to_string(i) + "_" + what; }

/// `dir/NAME.vdb` -> (`dir`, `NAME.parts`).
std::pair<fs::path, std::string> split(const std::string& manifest)
{
    const fs::path p(manifest);
    return {p.parent_path(), p.stem().string() + ".parts"};
}

/// `part` (of type GridT) clipped to `owned` (index space) and merged into `whole` (null: it
/// becomes `part`); false when `part` is not a GridT.
template<typename GridT>
bool clipAndMerge(GridBase::Ptr& whole, const GridBase::Ptr& part, const CoordBBox& owned)
{
    auto q = GridBase::grid<GridT>(part);
    if (!q) return false;
    q->tree().clip(owned);
    if (!whole) {
        whole = q;
        return true;
    }
    auto w = GridBase::grid<GridT>(whole);
    mergeDisjoint(w, q); // every leaf of the part moves over: owned boxes are disjoint
    return true;
}

} // namespace

std::string partsFolderName(const std::string& manifest) { return split(manifest).second; }

std::string partFileName(const std::string& manifest, long index)
{
    char name[32];
    std::snprintf(name, sizeof name, "part-%05ld.vdb", index);
    return partsFolderName(manifest) + "/" + name;
}

PartWriter::PartWriter(std::string manifest, const std::string& tag, bool owns) : manifest_(std::move(manifest)), owns_(owns)
{
    const auto [dir, name] = split(manifest_);
    folder_ = (dir / name).string();
    temporary_ = (dir / (name + ".tmp-" + (tag.empty() ? std::to_string(::getpid()) : tag))).string();
    if (!owns_) return;
    std::error_code ec;
    fs::remove_all(temporary_, ec);
    if (!fs::create_directory(temporary_, ec) || ec)
        throw FileError(manifest_, "cannot make the parts folder " + temporary_ + ": " + ec.message());
}

PartWriter::~PartWriter()
{
    if (committed_ || !owns_) return;
    std::error_code ec;
    fs::remove_all(temporary_, ec);
}

void PartWriter::add(const Stack& part, const CoordBBox& owned, long index)
{
    if (committed_) throw Error("internal: PartWriter::add after commit");
    const std::string file = partFileName(manifest_, index < 0 ? long(parts_.size()) : index);
    MetaMap extra;
    extra.insertMeta("exshade_part_min", Vec3IMetadata(owned.min().asVec3i()));
    extra.insertMeta("exshade_part_max", Vec3IMetadata(owned.max().asVec3i()));
    const std::string path = (fs::path(temporary_) / fs::path(file).filename()).string();
    writeStack(path, part, extra);
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (!ec) bytes_ += size;
    parts_.push_back({file, owned, activeBoxWithin(*part.density, owned),
                      part.levels.empty() ? CoordBBox() : activeBoxWithin(*part.levels[0], owned)});
}

void PartWriter::setParts(std::vector<Part> parts, uint64_t bytes)
{
    parts_ = std::move(parts);
    bytes_ = bytes;
}

void PartWriter::commit(const StackInfo& info, int levels)
{
    if (!owns_) throw Error("internal: PartWriter::commit by a writer that does not own the folder");
    if (parts_.empty()) throw FileError(manifest_, "nothing to write: no part was prepared");
    MetaMap meta = stackMetadata(info, levels);
    meta.insertMeta("exshade_parts", Int32Metadata(int(parts_.size())));
    for (int i = 0; i < int(parts_.size()); ++i) {
        meta.insertMeta(key(i, "file"), StringMetadata(parts_[size_t(i)].file));
        meta.insertMeta(key(i, "min"), Vec3IMetadata(parts_[size_t(i)].owned.min().asVec3i()));
        meta.insertMeta(key(i, "max"), Vec3IMetadata(parts_[size_t(i)].owned.max().asVec3i()));
        const auto box = [&](const char* what, const std::optional<CoordBBox>& b) {
            if (!b) return;
            meta.insertMeta(key(i, (std::string(what) + "_min").c_str()), Vec3IMetadata(b->min().asVec3i()));
            meta.insertMeta(key(i, (std::string(what) + "_max").c_str()), Vec3IMetadata(b->max().asVec3i()));
        };
        box("density", parts_[size_t(i)].density);
        box("normals", parts_[size_t(i)].normals);
    }
    // an older stack of this name (its manifest and parts) moves aside first, is restored if the
    // new one cannot take its place, and goes once it has
    std::error_code ec;
    const std::string suffix = ".old-" + std::to_string(::getpid());
    const std::string oldFolder = folder_ + suffix, oldManifest = manifest_ + suffix;
    const bool hadFolder = fs::exists(folder_, ec), hadManifest = fs::exists(manifest_, ec);
    const auto restore = [&] {
        std::error_code e;
        if (hadFolder) fs::rename(oldFolder, folder_, e);
        if (hadManifest) fs::rename(oldManifest, manifest_, e);
    };
    if (hadManifest) {
        fs::rename(manifest_, oldManifest, ec);
        if (ec) throw FileError(manifest_, "cannot move the old manifest aside: " + ec.message());
    }
    if (hadFolder) {
        fs::remove_all(oldFolder, ec);
        fs::rename(folder_, oldFolder, ec);
        if (ec) {
            const std::string why = ec.message();
            restore();
            throw FileError(manifest_, "cannot move the old parts folder " + folder_ + " aside: " + why);
        }
    }
    fs::rename(temporary_, folder_, ec);
    if (ec) {
        const std::string why = ec.message();
        restore();
        throw FileError(manifest_, "cannot move the parts into " + folder_ + ": " + why);
    }
    try {
        io::writeVdbAtomically(manifest_, GridCPtrVec{}, meta);
    } catch (...) {
        std::error_code e;
        fs::remove_all(folder_, e); // no manifest: no parts either
        restore();
        committed_ = true; // the temporary folder is gone (it became folder_)
        throw;
    }
    committed_ = true;
    if (hadFolder) fs::remove_all(oldFolder, ec);
    if (hadManifest) fs::remove(oldManifest, ec);
}

bool isPartitioned(const MetaMap& meta) { return bool(meta["exshade_parts"]); }

std::vector<Part> partsOf(const std::string& manifest, const MetaMap& meta)
{
    const auto count = meta.getMetadata<Int32Metadata>("exshade_parts");
    if (!count) throw FileError(manifest, "exshade_parts is not an integer");
    const int n = count->value();
    if (n < 1 || n > kMaxParts)
        throw FileError(manifest, "exshade_parts is " + std::to_string(n) + " (expected 1 .. " + std::to_string(kMaxParts) + ")");
    const std::string folder = partsFolderName(manifest) + "/";
    std::vector<Part> parts;
    for (int i = 0; i < n; ++i) {
        const auto file = meta.getMetadata<StringMetadata>(key(i, "file"));
        const auto lo = meta.getMetadata<Vec3IMetadata>(key(i, "min"));
        const auto hi = meta.getMetadata<Vec3IMetadata>(key(i, "max"));
        if (!file || !lo || !hi)
            throw FileError(manifest, "part " + std::to_string(i) + ": " + key(i, "file") + ", _min or _max is missing or of the wrong type");
        const std::string& f = file->value();
        // a part lies in the parts folder, named without a path: nothing else can be opened
        const std::string base = f.substr(std::min(f.size(), folder.size()));
        if (f.compare(0, folder.size(), folder) != 0 || base.empty() || base.find('/') != std::string::npos ||
            base == "." || base == "..")
            throw FileError(manifest, "part " + std::to_string(i) + ": '" + f.substr(0, 80) + "' is not a file in " + folder);
        const CoordBBox box(Coord(lo->value()), Coord(hi->value()));
        if (box.empty()) throw FileError(manifest, "part " + std::to_string(i) + ": its owned box is empty");
        constexpr int kReach = 1 << 30; // (index coordinates a grid can hold, with room to grow a box)
        for (int a = 0; a < 3; ++a)
            if (box.min()[a] < -kReach || box.max()[a] > kReach)
                throw FileError(manifest, "part " + std::to_string(i) + ": its owned box reaches past +-2^30");
        for (int j = 0; j < i; ++j)
            if (parts[size_t(j)].owned.hasOverlap(box))
                throw FileError(manifest, "parts " + std::to_string(j) + " and " + std::to_string(i) + " own overlapping boxes");
        const auto recorded = [&](const char* what) -> std::optional<CoordBBox> {
            const auto l = meta.getMetadata<Vec3IMetadata>(key(i, (std::string(what) + "_min").c_str()));
            const auto h = meta.getMetadata<Vec3IMetadata>(key(i, (std::string(what) + "_max").c_str()));
            if (!l || !h) return std::nullopt;
            const CoordBBox b(Coord(l->value()), Coord(h->value()));
            if (!b.empty() && !box.isInside(b))
                throw FileError(manifest, "part " + std::to_string(i) + ": " + key(i, what) + "_min / _max lie outside its owned box");
            return b.empty() ? CoordBBox() : b;
        };
        parts.push_back({f, box, recorded("density"), recorded("normals")});
    }
    return parts;
}

std::string partPath(const std::string& manifest, const Part& part)
{
    return (split(manifest).first / part.file).string();
}

namespace {

/// Part p's grids among `names` (those marked `present`; at part 0 an `optional` name the part
/// lacks is marked absent), each checked: the part's own box record is the manifest's, every grid
/// on one transform; failures name the manifest and the part.
GridPtrVec readPartGrids(const std::string& manifest, const std::vector<Part>& parts, size_t p,
                         const std::vector<std::string>& names, const std::vector<std::string>& optional,
                         std::vector<bool>& present)
{
    const std::string path = partPath(manifest, parts[p]);
    const std::string where = "part " + std::to_string(p) + " (" + parts[p].file + ")";
    std::vector<std::string> want;
    io::VdbContents listed;
    try {
        listed = io::readVdbMetadata(path);
    } catch (const FileError& e) {
        throw FileError(manifest, where + ": " + e.what());
    }
    for (size_t i = 0; i < names.size(); ++i) {
        const bool has = std::any_of(listed.summary.grids.begin(), listed.summary.grids.end(),
                                     [&](const auto& g) { return g.name == names[i]; });
        const bool isOptional = std::find(optional.begin(), optional.end(), names[i]) != optional.end();
        if (p == 0) present[i] = has || !isOptional;
        if (present[i] && !has) throw FileError(manifest, where + ": grid '" + names[i] + "' is missing");
        if (present[i]) want.push_back(names[i]);
    }
    {
        // the part's own record of its box must be the manifest's
        const auto lo = listed.metadata ? listed.metadata->getMetadata<Vec3IMetadata>("exshade_part_min") : nullptr;
        const auto hi = listed.metadata ? listed.metadata->getMetadata<Vec3IMetadata>("exshade_part_max") : nullptr;
        if (!lo || !hi || CoordBBox(Coord(lo->value()), Coord(hi->value())) != parts[p].owned)
            throw FileError(manifest, where + ": its exshade_part_min / _max are missing or not the manifest's box");
    }
    GridPtrVec grids;
    try {
        grids = io::readVdbGrids(path, want);
    } catch (const FileError& e) {
        throw FileError(manifest, where + ": " + e.what());
    }
    for (size_t k = 0; k < grids.size(); ++k)
        if (grids[k]->transform() != grids[0]->transform())
            throw FileError(manifest, where + ": grid '" + want[k] + "' is not on the transform of its part's '" + want[0] +
                                          "' (a part holds every grid at one resolution)");
    return grids;
}

uint64_t memoryOf(const GridPtrVec& grids)
{
    uint64_t n = 0;
    for (const auto& g : grids) n += g->memUsage();
    return n;
}

void checkHeld(const std::string& manifest, uint64_t held, const std::string& where)
{
    const uint64_t limit = io::memoryLimitBytes();
    if (held > limit)
        throw FileError(manifest, "its parts need more than the " + std::to_string(limit >> 20) +
                                      " MiB memory limit (physical memory, or EXSHADE_MEMORY_LIMIT_MB), at " + where);
}

std::string partLabel(const std::vector<Part>& parts, size_t p)
{
    return "part " + std::to_string(p) + " (" + parts[p].file + ")";
}

} // namespace

GridPtrVec readMergedGrids(const std::string& manifest, const std::vector<Part>& parts, const std::vector<std::string>& names,
                           const std::vector<std::string>& optional)
{
    GridPtrVec whole(names.size());
    std::vector<bool> present(names.size(), true);
    uint64_t held = 0; // the memory of the grids read so far
    for (size_t p = 0; p < parts.size(); ++p) {
        const GridPtrVec grids = readPartGrids(manifest, parts, p, names, optional, present);
        const std::string where = partLabel(parts, p);
        checkHeld(manifest, held += memoryOf(grids), where);
        size_t k = 0;
        for (size_t i = 0; i < names.size(); ++i) {
            if (!present[i]) continue;
            GridBase::Ptr g = grids[k++];
            if (whole[i] && (g->type() != whole[i]->type() || g->transform() != whole[i]->transform()))
                throw FileError(manifest, where + ": grid '" + names[i] + "' differs in type or transform from part 0's");
            if (!clipAndMerge<FloatGrid>(whole[i], g, parts[p].owned) && !clipAndMerge<Vec3SGrid>(whole[i], g, parts[p].owned))
                throw FileError(manifest, where + ": grid '" + names[i] + "' is neither a float nor a Vec3s grid");
        }
    }
    return whole;
}

std::optional<Manifest> readManifest(const std::string& path)
{
    if (!isStackFile(path)) return std::nullopt;
    const auto contents = io::readVdbMetadata(path);
    const MetaMap& meta = *contents.metadata;
    if (!isPartitioned(meta)) return std::nullopt;
    Manifest m;
    m.info = readStackInfo(path, meta);
    if (m.info.formatVersion == 1) throw FileError(path, "a stack of format 1 cannot be partitioned");
    m.levels = stackLevelCount(path, meta);
    m.parts = partsOf(path, meta);
    return m;
}

Stack readPart(const std::string& manifest, const Manifest& m, size_t p)
{
    if (p >= m.parts.size()) throw Error("internal: part " + std::to_string(p) + " of " + std::to_string(m.parts.size()));
    std::vector<std::string> names{"density"};
    for (int i = 0; i < m.levels; ++i) names.push_back("normal_level_" + std::to_string(i));
    std::vector<bool> present(names.size(), true);
    const GridPtrVec grids = readPartGrids(manifest, m.parts, p, names, {}, present);
    const std::string where = partLabel(m.parts, p);
    checkHeld(manifest, memoryOf(grids), where);
    Stack s;
    s.info = m.info;
    s.density = GridBase::grid<FloatGrid>(grids[0]);
    if (!s.density) throw FileError(manifest, where + ": grid 'density' is not a float grid");
    for (size_t k = 1; k < grids.size(); ++k) {
        auto g = GridBase::grid<Vec3SGrid>(grids[k]);
        if (!g) throw FileError(manifest, where + ": grid '" + names[k] + "' is not a Vec3s grid");
        s.levels.push_back(g);
    }
    return s;
}

} // namespace exshade::stack
