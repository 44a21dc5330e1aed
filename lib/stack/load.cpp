#include "stack/load.h"
#include "common/error.h"
#include "stack/prepare.h"
#include <cstdio>

namespace exshade::stack {

std::shared_ptr<Stack> loadForRendering(const std::string& path, const std::string& grid, bool quiet)
{
    StackReadOptions sro;
    sro.gradient = false; // shading reads the normal levels
    if (auto st = readStackIfStack(path, sro)) {
        if (!grid.empty()) throw UsageError("--grid applies to a plain .vdb, not to the stack " + path);
        return std::make_shared<Stack>(std::move(*st));
    }
    PrepOptions po;
    po.import.grid = grid;
    po.fullResolution = true; // nothing is written: coarsening would cost time and accuracy for no bytes saved
    auto vol = io::importVolume(path, po.import); // the formats exshade-prep reads
    if (!quiet)
        std::fprintf(stderr, "exshade-render: note: %s is not an exshade stack; computing gradients at load "
                             "with the defaults (exshade-prep gives more control)\n", path.c_str());
    return std::make_shared<Stack>(prepare(std::move(vol), po).stack);
}

} // namespace exshade::stack
