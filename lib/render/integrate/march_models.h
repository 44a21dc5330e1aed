// exshade/render/integrate/march_models.h — a frame's tiles marched with one shading model.
// Contract: marchModel<S> runs the frame's tiles in parallel (TBB) with shader S, choosing the
// Integrator's walk (skipping or not), term layers and Aux sums from the options once per frame.
// Each model's instantiations live in their own translation unit (march_*.cpp), declared here,
// so they compile in parallel; adding a shading model is its shader file in shade/, one
// declaration here, one instantiation file and one line of render()'s dispatch (renderer.cpp).
#pragma once
#include "render/integrate/integrator.h"
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

namespace exshade::render::detail {

using FrameStats = tbb::enumerable_thread_specific<TileStats>;

/// The frame's tiles in parallel, one Integrator (walk, shader, row buffers) per task.
template<class Walk, class S, bool Layers, bool Aux>
void marchTiles(const FrameJob& job, FrameStats& stats, Progress& bar)
{
    const int tilesY = (job.camera.height() + job.tile - 1) / job.tile;
    tbb::parallel_for(tbb::blocked_range<int>(0, job.tilesX * tilesY), [&](const tbb::blocked_range<int>& r) {
        Integrator<Walk, S, Layers, Aux>(job).tiles(r, stats.local(), bar);
    });
}

/// Shader S with the walk the options ask for, and with the depth and N sums (Aux) only when a
/// plane beyond the colour is asked for (term layers always have them).
template<class S, bool Layers>
void marchWalk(const FrameJob& job, FrameStats& stats, Progress& bar)
{
    const RenderOptions& o = job.options;
    const bool aux = Layers || o.depthLayer || o.normalLayer;
    const auto run = [&](auto auxC) {
        constexpr bool A = decltype(auxC)::value;
        if (o.skip) marchTiles<LatticeWalk, S, Layers, A>(job, stats, bar);
        else marchTiles<DenseWalk, S, Layers, A>(job, stats, bar);
    };
    if (aux) run(std::true_type());
    else if constexpr (!Layers) run(std::false_type());
}

/// Shader S, with term layers when the options ask and S has terms (exaggerated shading).
template<class S, bool WithLayers>
void marchModel(const FrameJob& job, FrameStats& stats, Progress& bar)
{
    if constexpr (WithLayers) {
        if (job.options.termLayers) return marchWalk<S, true>(job, stats, bar);
    }
    marchWalk<S, false>(job, stats, bar);
}

void marchNone(const FrameJob& job, FrameStats& stats, Progress& bar);                 // march_none.cpp
void marchLit(const FrameJob& job, FrameStats& stats, Progress& bar);                  // march_one_level.cpp
void marchToon(const FrameJob& job, FrameStats& stats, Progress& bar);                 // march_one_level.cpp
template<int L> void marchExaggerated(const FrameJob& job, FrameStats& stats, Progress& bar); // march_exaggerated.cpp.in

} // namespace exshade::render::detail
