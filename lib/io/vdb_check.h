// exshade/io/vdb_check.h — a structural check of a .vdb file before OpenVDB parses it.
// Contract: walks the header, the file metadata and every grid descriptor (whose offsets say where
// each grid's data ends) without reading grid data; every length and offset must fit in the file.
// A truncated or corrupt file throws FileError naming the file and what is wrong, instead of
// OpenVDB trying to allocate gigabytes from a garbage length. Reads only; thread-safe.
#pragma once
#include <string>

namespace exshade::io {

void checkVdbFile(const std::string& path);

} // namespace exshade::io
