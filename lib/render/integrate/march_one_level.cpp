// The lit and toon marchers (integrate/march_models.h); the unshaded one is march_none.cpp.
#include "render/integrate/march_models.h"
#include "render/shade/one_level.h"

namespace exshade::render::detail {

void marchLit(const FrameJob& job, FrameStats& stats, Progress& bar) { marchModel<ShadeOneLevel<false>, false>(job, stats, bar); }
void marchToon(const FrameJob& job, FrameStats& stats, Progress& bar) { marchModel<ShadeOneLevel<true>, false>(job, stats, bar); }

} // namespace exshade::render::detail
