// The unshaded, lit and toon marchers (integrate/march_models.h).
#include "render/integrate/march_models.h"
#include "render/shade/none.h"
#include "render/shade/one_level.h"

namespace exshade::render::detail {

void marchNone(const FrameJob& job, FrameStats& stats, Progress& bar) { marchModel<ShadeNone, false>(job, stats, bar); }
void marchLit(const FrameJob& job, FrameStats& stats, Progress& bar) { marchModel<ShadeOneLevel<false>, false>(job, stats, bar); }
void marchToon(const FrameJob& job, FrameStats& stats, Progress& bar) { marchModel<ShadeOneLevel<true>, false>(job, stats, bar); }

} // namespace exshade::render::detail
