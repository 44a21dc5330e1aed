// bench_skipping: exshade's occupancy-tree skipping against OpenVDB's VolumeRayIntersector (HDDA
// over the grid's active leaves, dilated once for trilinear support) on the same lattice, the same
// transfer table and the same compositing (unshaded, so the marching is what is timed).
// Prints frame times (median of 5) and the largest pixel difference between the two.
// Usage: bench_skipping STACK.vdb...
#include "common/progress.h"
#include "render/renderer.h"
#include "render/march/sampler.h"
#include "stack/stack_file.h"
#include <openvdb/tools/RayIntersector.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace exshade;
using namespace openvdb;

namespace {

std::vector<float> intersectorRender(const stack::Stack& s, const render::Scene& scene, const render::Camera& cam, double termination)
{
    const FloatGrid& d = *s.density;
    const tools::VolumeRayIntersector<FloatGrid> master(d, 1);
    const int W = cam.width(), H = cam.height();
    std::vector<float> rgba(size_t(W) * H * 4, 0.0f);
    const double dt = scene.stepWorld();
    tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& r) {
        tools::VolumeRayIntersector<FloatGrid> inter(master);
        render::Trilinear<FloatGrid> dens(d);
        const auto& table = scene.table();
        for (int py = r.begin(); py != r.end(); ++py)
            for (int px = 0; px < W; ++px) {
                const auto ray = cam.ray(px + 0.5, py + 0.5);
                const Vec3d ow(ray.origin.x, ray.origin.y, ray.origin.z);
                const Vec3d oi = d.worldToIndex(ow);
                const Vec3d di = d.worldToIndex(ow + Vec3d(ray.dir.x, ray.dir.y, ray.dir.z)) - oi;
                if (!inter.setIndexRay(math::Ray<double>(oi, di))) continue;
                float C[3] = {0, 0, 0}, A = 0;
                double t0, t1;
                while (A < termination && inter.march(t0, t1)) {
                    for (int64_t k = int64_t(std::ceil(t0 / dt)); double(k) * dt <= t1 && A < termination; ++k) {
                        const Vec3d p = oi + double(k) * dt * di;
                        const auto c = table(dens(float(p[0]), float(p[1]), float(p[2])));
                        if (c[3] <= 0.0f) continue;
                        const float w = (1 - A) * c[3];
                        for (int i = 0; i < 3; ++i) C[i] += w * c[i];
                        A += w;
                    }
                }
                float* o = &rgba[(size_t(py) * W + px) * 4];
                o[0] = C[0]; o[1] = C[1]; o[2] = C[2]; o[3] = A;
            }
    });
    return rgba;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

} // namespace

int main(int argc, char** argv)
{
    openvdb::initialize();
    std::printf("| stack | exshade occupancy tree s | VolumeRayIntersector s | no skipping s | intersector / exshade | max pixel difference |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (int a = 1; a < argc; ++a) {
        const auto s = stack::readStack(argv[a]);
        const auto f = render::ValueFrame::of(s.info.thresholdLo, s.info.p99, s.info.valueMin, s.info.valueMax);
        const auto tf = render::TransferFunction::preset("auto", f);
        render::RenderOptions ro;
        ro.model = shading::Model::None;
        const render::Scene scene(std::make_shared<const stack::Stack>(s), tf, ro);
        render::CameraOptions co;
        const render::Camera cam = render::cameraFor(scene, co);
        std::vector<double> te, ti, tn;
        render::Image img;
        std::vector<float> ref;
        for (int rep = 0; rep < 5; ++rep) {
            Timer t;
            img = render::render(scene, cam, ro);
            te.push_back(t.seconds());
            t.reset();
            ref = intersectorRender(s, scene, cam, ro.termination);
            ti.push_back(t.seconds());
            auto off = ro;
            off.skip = false;
            t.reset();
            render::render(scene, cam, off);
            tn.push_back(t.seconds());
        }
        double mx = 0;
        for (size_t i = 0; i < ref.size(); ++i) mx = std::max(mx, double(std::fabs(ref[i] - img.rgba[i])));
        std::printf("| %s | %.4f | %.4f | %.4f | %.2fx | %.2g |\n", argv[a], median(te), median(ti), median(tn),
                    median(ti) / median(te), mx);
    }
    return 0;
}
