// The exaggerated marchers of 5 and 6 levels (integrate/march_models.h): each level count in its
// own instantiation, the files compiled in parallel.
#include "render/integrate/march_models.h"
#include "render/shade/exaggerated.h"

namespace exshade::render::detail {

template<int L>
void marchExaggerated(const FrameJob& job, FrameStats& stats, Progress& bar)
{
    marchModel<ShadeExaggerated<L>, true>(job, stats, bar);
}

template void marchExaggerated<5>(const FrameJob&, FrameStats&, Progress&);
template void marchExaggerated<6>(const FrameJob&, FrameStats&, Progress&);

} // namespace exshade::render::detail
