#include "render/renderer.h"
#include "common/error.h"
#include "common/progress.h"
#include "render/integrate/march_models.h"
#include <cmath>
#include <string>
#include <utility>

namespace exshade::render {

void RenderOptions::validate() const
{
    SceneOptions::validate();
    if (!(glm::length(light) > 0.0) || !std::isfinite(glm::length(light))) throw UsageError("--light must be a non-zero vector");
    shade.validate();
    if (focus && !(focusRadius >= 0.0 && std::isfinite(focusRadius)))
        throw UsageError("--focus-radius must be >= 0 (0: a quarter of the scene's diagonal)");
    if (focus && !(std::isfinite((*focus).x) && std::isfinite((*focus).y) && std::isfinite((*focus).z)))
        throw UsageError("--focus must be a finite point");
    if (!(termination > 0.5 && termination <= 1.0)) throw UsageError("--termination must be in (0.5, 1]");
    const bool exaggerated = model == shading::Model::Exaggerated;
    if (termLayers && !exaggerated) throw UsageError("--layers: the term layers exist for --shading exaggerated only");
    if (focus && !exaggerated) throw UsageError("--focus: a point of interest applies to --shading exaggerated only");
}

void RenderOptions::validateFor(const stack::Stack& s) const
{
    validate();
    SceneOptions::validateFor(s);
}

double RenderOptions::focusRadiusFor(const Scene& scene) const
{
    // at least a step: a scene of one voxel has no diagonal, and a zero radius no falloff
    return focusRadius > 0.0 ? focusRadius
                             : std::max(scene.stepWorld(), 0.25 * glm::length(scene.worldMax() - scene.worldMin()));
}

namespace detail {

FrameContext::FrameContext(const Scene& scene, const RenderOptions& o, const shading::Params& p, const glm::vec3& l)
    : normals(scene.normals()), params(p), light(l), focus(o.focus, o.focus ? o.focusRadiusFor(scene) : 0.0), level(o.level)
{
}

} // namespace detail

Camera cameraFor(const Scene& scene, const CameraOptions& options)
{
    const auto& in = scene.stack().info;
    return Camera(options, scene.worldMin(), scene.worldMax(), glm::dvec3(in.up[0], in.up[1], in.up[2]),
                  in.frame == "RAS");
}

Image render(const Scene& scene, const Camera& camera, const RenderOptions& o, RenderStats* stats)
{
    Image img;
    render(scene, camera, o, img, stats);
    return img;
}

namespace {

/// Every plane the options ask for, cleared (a reused image's too), the others emptied.
void preparePlanes(Image& img, const Camera& camera, const RenderOptions& o, int levels)
{
    const size_t n = size_t(camera.width()) * size_t(camera.height());
    const auto plane = [](std::vector<float>& v, size_t size) { size ? v.assign(size, 0.0f) : v.clear(); };
    img.width = camera.width();
    img.height = camera.height();
    img.termCount = o.termLayers ? levels : 0;
    plane(img.rgba, n * 4);
    plane(img.depth, o.depthLayer ? n : 0);
    plane(img.normal, o.normalLayer ? n * 3 : 0);
    plane(img.albedo, o.termLayers ? n * 3 : 0);
    plane(img.terms, o.termLayers ? n * 3 * size_t(levels) : 0);
}

/// The frame's tiles marched with the options' model (one line a model).
void marchFrame(const detail::FrameJob& job, detail::FrameStats& stats, Progress& bar, int levels)
{
    using namespace detail;
    static constexpr void (*exaggerated[shading::kMaxLevels])(const FrameJob&, FrameStats&, Progress&) = {
        marchExaggerated<1>, marchExaggerated<2>, marchExaggerated<3>, marchExaggerated<4>,
        marchExaggerated<5>, marchExaggerated<6>, marchExaggerated<7>, marchExaggerated<8>};
    switch (job.options.model) {
    case shading::Model::None: return marchNone(job, stats, bar);
    case shading::Model::Lit: return marchLit(job, stats, bar);
    case shading::Model::Toon: return marchToon(job, stats, bar);
    case shading::Model::Exaggerated:
        if (levels < 1 || levels > shading::kMaxLevels) throw Error("internal: exaggerated shading with " + std::to_string(levels) + " levels");
        return exaggerated[levels - 1](job, stats, bar);
    }
}

} // namespace

void render(const Scene& scene, const Camera& camera, const RenderOptions& o, Image& img, RenderStats* stats)
{
    o.validateFor(scene.stack());
    scene.check(o);
    Timer timer;
    shading::Params params = o.shade;
    params.levels = o.levelsIn(scene.stack()); // the scene's, for exaggerated shading (Scene::check)
    const detail::FrameContext context(scene, o, params, glm::vec3(glm::normalize(camera.toWorld(glm::normalize(o.light)))));
    preparePlanes(img, camera, o, params.levels);
    constexpr int kTile = 16;
    const int tx = (camera.width() + kTile - 1) / kTile, ty = (camera.height() + kTile - 1) / kTile;
    detail::FrameStats tstats;
    Progress bar("render", uint64_t(tx) * ty, o.progress);
    marchFrame(detail::FrameJob{scene, o, context, camera, img, tx, kTile}, tstats, bar, params.levels);
    bar.finish();
    if (stats) {
        *stats = RenderStats{};
        for (const auto& t : tstats) {
            stats->samples += t.samples;
            stats->shaded += t.shaded;
            stats->jumps += t.jumps;
        }
        stats->seconds = timer.seconds();
    }
}

} // namespace exshade::render
