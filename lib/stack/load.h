// exshade/stack/load.h — the stack a render reads: a stack file as it is, or any volume
// exshade-prep reads, prepared at load with exshade-prep's defaults.
// Contract: a stack (stack::isStackFile) is read without its gradient grid (shading reads the
// normal levels); `grid` (exshade-render's --grid) applies to a plain .vdb only, and is a
// UsageError for a stack. Any other file is imported (io::importVolume, its float grid `grid`,
// else the first) and prepared with the default PrepOptions at full resolution (nothing is written), after a note on stderr that names
// exshade-render and the file, unless `quiet`. Throws what readStack, importVolume and prepare
// throw.
#pragma once
#include "stack/stack_file.h"
#include <memory>
#include <string>

namespace exshade::stack {

std::shared_ptr<Stack> loadForRendering(const std::string& path, const std::string& grid, bool quiet);

} // namespace exshade::stack
