// exshade/tools/exshade-view/page_files.h — the page's files (page/), built into the binary
// (page_files.cpp is generated from them by cmake/embed_files.cmake), so the server serves nothing
// it was not built with.
#pragma once
#include <cstddef>

namespace exshade::tools::view {

struct PageFile {
    const char* path; ///< "/viewer.js"
    const char* type; ///< its Content-Type
    const unsigned char* data;
    size_t size;
};

extern const PageFile kPageFiles[];
extern const size_t kPageFileCount;

} // namespace exshade::tools::view
