#include "render/pick.h"
#include "render/march/ray_span.h"
#include <openvdb/tools/Interpolation.h>
#include <cmath>

namespace exshade::render {

std::optional<glm::dvec3> pick(const Scene& scene, const Camera& camera, double px, double py, double opacity)
{
    if (!(opacity > 0.0 && opacity < 1.0) || !scene.anyVisible()) return std::nullopt;
    const openvdb::FloatGrid& density = *scene.stack().density;
    const openvdb::math::Transform& xf = density.transform();
    const Ray ray = camera.ray(px, py);
    const openvdb::Vec3d ow(ray.origin.x, ray.origin.y, ray.origin.z), dw(ray.dir.x, ray.dir.y, ray.dir.z);
    const openvdb::Vec3d oi = xf.worldToIndex(ow), di = xf.worldToIndex(ow + dw) - oi; // index units a world unit
    double t0, t1;
    if (!detail::clipRay(oi, di, scene.indexBox(), t0, t1)) return std::nullopt;
    const double dt = scene.stepWorld();
    auto acc = density.getConstAccessor();
    const TransferTable& table = scene.table();
    double transmitted = 1.0, tPrev = 0.0;
    const double target = 1.0 - opacity;
    const int64_t kFirst = int64_t(std::ceil(t0 / dt)), kEnd = int64_t(std::floor(t1 / dt));
    for (int64_t k = kFirst; k <= kEnd; ++k) {
        const double t = double(k) * dt;
        const float v = openvdb::tools::BoxSampler::sample(acc, oi + t * di);
        const double a = std::min(1.0, double(table(v)[3]));
        if (a > 0.0) {
            const double next = transmitted * (1.0 - a);
            if (next <= target) {
                // the crossing within the step that ends at t: (1 - a)^f = target / transmitted
                const double f = a >= 1.0 ? 0.0 : std::log(target / transmitted) / std::log(1.0 - a);
                const double tc = k == kFirst ? t : tPrev + (t - tPrev) * std::clamp(f, 0.0, 1.0);
                return ray.origin + tc * ray.dir;
            }
            transmitted = next;
        }
        tPrev = t;
    }
    return std::nullopt;
}

} // namespace exshade::render
