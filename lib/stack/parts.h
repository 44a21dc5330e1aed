// exshade/stack/parts.h — the partitioned stack: a stack written part by part, so that no process
// holds all of it (see docs/STACK_FORMAT.md, "Partitioned stacks").
// Contract: `NAME.vdb` is the manifest, a .vdb without grids whose file metadata is the stack's
// (exshade_format_version and every other exshade_* key) plus exshade_parts, the part count, and
// for each part i exshade_part_<i>_file (its path relative to the manifest's folder, inside
// NAME.parts/), exshade_part_<i>_min / _max (the index box it owns, inclusive) and
// exshade_part_<i>_density_min / _max and _normals_min / _max (Part::density, Part::normals: an
// empty box is written as min > max). Each part file
// is itself a stack: every grid on the density's transform, holding the part's owned box grown by
// a one-voxel halo (what a trilinear sample at its faces reads). Owned boxes are disjoint; read
// together (each grid clipped to its owned box and merged), the parts make the stack a whole prep
// writes at the same precision. PartWriter writes the parts into a temporary folder and, on
// commit, moves it into place and writes the manifest last (atomically; an older stack of the
// name is moved aside first and restored if that fails), so a failure leaves neither a new
// manifest nor a parts folder. A manifest naming a missing, unreadable or inconsistent
// part throws FileError naming the manifest, the part and the problem.
#pragma once
#include "stack/stack_file.h"
#include <openvdb/openvdb.h>
#include <optional>
#include <string>
#include <vector>

namespace exshade::stack {

/// One part of a partitioned stack: its file, relative to the manifest's folder, and the index
/// box it owns.
struct Part {
    std::string file;
    openvdb::CoordBBox owned;
    /// The bounding boxes of the part's active density voxels and active level-0 voxels within its
    /// owned box (empty boxes when it has none): their unions over the parts are the whole stack's
    /// (a render over MPI ranks anchors its lattice and frames its camera by them). Absent from a
    /// manifest that does not record them.
    std::optional<openvdb::CoordBBox> density, normals;
};

/// The bounding box of the grid's active values within `box`.
template<typename GridT>
openvdb::CoordBBox activeBoxWithin(const GridT& grid, const openvdb::CoordBBox& box)
{
    openvdb::CoordBBox b;
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        if (it.isVoxelValue()) {
            if (box.isInside(it.getCoord())) b.expand(it.getCoord());
            continue;
        }
        openvdb::CoordBBox t;
        it.getBoundingBox(t);
        t.intersect(box);
        if (!t.empty()) b.expand(t);
    }
    return b;
}

/// At most this many parts in one manifest (a hostile count is refused before anything is read).
inline constexpr int kMaxParts = 1 << 14;

/// Writes a partitioned stack: the parts as they come, then the manifest.
class PartWriter {
public:
    /// `manifest` is the stack's path (NAME.vdb); its folder must exist. The temporary parts
    /// folder is NAME.parts.tmp-TAG (TAG: this process's id when empty); the writer that `owns`
    /// it makes it, and removes it unless committed; the others (a distributed prep's further
    /// ranks, on a shared file system) write their parts into it and leave it to the owner.
    explicit PartWriter(std::string manifest, const std::string& tag = "", bool owns = true);
    ~PartWriter();
    PartWriter(const PartWriter&) = delete;
    PartWriter& operator=(const PartWriter&) = delete;
    /// Writes `part` (its grids already clipped to `owned` grown by the halo) as part-NNNNN.vdb,
    /// NNNNN being `index` (the next number when negative).
    void add(const Stack& part, const openvdb::CoordBBox& owned, long index = -1);
    /// The parts every writer wrote into the folder (a distributed prep's ranks), and their
    /// bytes, for the owner's manifest: they replace this writer's list.
    void setParts(std::vector<Part> parts, uint64_t bytes);
    /// The parts folder into place, then the manifest with `info` and `levels` (the owner only).
    void commit(const StackInfo& info, int levels);
    const std::vector<Part>& parts() const { return parts_; }
    uint64_t bytes() const { return bytes_; } ///< of the part files so far

private:
    std::string manifest_, folder_, temporary_;
    std::vector<Part> parts_;
    uint64_t bytes_ = 0;
    bool owns_ = true, committed_ = false;
};

/// "NAME.parts" for "dir/NAME.vdb": the parts folder's name, relative to the manifest's folder.
std::string partsFolderName(const std::string& manifest);
/// "NAME.parts/part-NNNNN.vdb": part `index`'s file, relative to the manifest's folder.
std::string partFileName(const std::string& manifest, long index);
/// Whether a stack file's metadata marks it as a manifest.
bool isPartitioned(const openvdb::MetaMap& meta);
/// The parts a manifest lists, checked: a count in [1, kMaxParts], each file a relative path
/// inside the parts folder, each box non-empty, the boxes disjoint.
std::vector<Part> partsOf(const std::string& manifest, const openvdb::MetaMap& meta);
/// The part's file as a path to open.
std::string partPath(const std::string& manifest, const Part& part);
/// The grids `names` of every part, each clipped to its part's owned box, merged into one grid a
/// name (in `names` order; the grid metadata of the first part). `optional` names may be absent
/// from every part (they are then null); a required grid missing from a part, a part whose own
/// box is not the manifest's, or parts that together exceed the memory limit (checked as each is
/// read) throw FileError.
openvdb::GridPtrVec readMergedGrids(const std::string& manifest, const std::vector<Part>& parts,
                                    const std::vector<std::string>& names, const std::vector<std::string>& optional = {});

/// A manifest's description: the stack's metadata, its level count and its parts, checked as
/// readStack checks them (no part is read).
struct Manifest {
    StackInfo info;
    int levels = 0;
    std::vector<Part> parts;
};
/// The manifest in `path`; nullopt when it is not a partitioned stack. Throws FileError as
/// readStack does.
std::optional<Manifest> readManifest(const std::string& path);
/// Part `p` of the manifest `path` as a stack of its own: its density and levels as the part file
/// holds them (its owned box grown by the halo; no gradient), the manifest's metadata; checked as
/// readMergedGrids checks each part, FileError naming the manifest and the part.
Stack readPart(const std::string& path, const Manifest& manifest, size_t p);

} // namespace exshade::stack
