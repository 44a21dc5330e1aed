// exshade/io/vdb_file.h — reading .vdb files safely: a structural check before OpenVDB parses.
// Contract: walks the header, the file metadata and every grid descriptor (whose offsets say where
// each grid's data ends) without reading grid data; every length and offset must fit in the file.
// A truncated or corrupt file throws FileError naming the file and what is wrong, instead of
// OpenVDB trying to allocate gigabytes from a garbage length. Reads only; thread-safe.
#pragma once
#include <openvdb/openvdb.h>
#include <string>

namespace exshade::io {

void checkVdbFile(const std::string& path);

/// Every grid and the file metadata of a .vdb, after checkVdbFile. Throws FileError naming the
/// file ("cannot read as OpenVDB: ...") for anything OpenVDB itself refuses.
struct VdbContents {
    openvdb::MetaMap::Ptr metadata;
    openvdb::GridPtrVecPtr grids;
};
VdbContents readVdbFile(const std::string& path);

} // namespace exshade::io
