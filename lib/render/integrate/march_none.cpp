// The unshaded marcher (integrate/march_models.h). Its own translation unit: it reads no normals,
// so it is built without -mf16c (which implies AVX, whose code for this loop measured 1.10x the
// time of SSE2's: docs/ARCHITECTURE.md, toolchain facts).
#include "render/integrate/march_models.h"
#include "render/shade/none.h"

namespace exshade::render::detail {

void marchNone(const FrameJob& job, FrameStats& stats, Progress& bar) { marchModel<ShadeNone, false>(job, stats, bar); }

} // namespace exshade::render::detail
