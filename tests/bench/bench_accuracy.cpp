// exshade accuracy benchmark: writes CSV tables for the charts of docs/ACCURACY.md.
//   gradients.csv  angular error at off-grid points (gradients trilinearly interpolated, as the
//                  renderer uses them) per scene, size, noise and estimator, and the time per
//                  million voxels;
//   smoothing.csv  Gaussian against bilateral per level: error against the exact smoothed normal
//                  on a sphere (radial, by symmetry) and on a cube's faces near its creases;
//   rendering.csv  image RMSE/PSNR (OpenImageIO's compare) against a reference (161^3, step 0.05)
//                  and frame time, over steps, estimators and levels;
//   stability.csv  the failure scenes: NaN count, zero normals, fallback share; images to docs/images.
// Usage: bench_accuracy OUTDIR IMAGEDIR
#include "common/progress.h"
#include "gradient/gradient.h"
#include "grids/scenes.h"
#include "image/image_io.h"
#include "render/renderer.h"
#include "stack/prepare.h"
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <openvdb/tools/Interpolation.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

using namespace exshade;
using openvdb::Vec3d;

namespace {

struct Err { double mean = 0, p95 = 0, max = 0; size_t n = 0; };

Err summarize(std::vector<double> e)
{
    Err r;
    r.n = e.size();
    if (e.empty()) return r;
    std::sort(e.begin(), e.end());
    double s = 0;
    for (double x : e) s += x;
    r.mean = s / e.size();
    r.p95 = e[size_t(0.95 * (e.size() - 1))];
    r.max = e.back();
    return r;
}

double angle(const Vec3d& a, const Vec3d& b)
{
    const double la = a.length(), lb = b.length();
    if (la == 0 || lb == 0) return 180.0;
    return std::acos(std::clamp(a.dot(b) / (la * lb), -1.0, 1.0)) * 180.0 / M_PI;
}

/// Random world points near the scene's isosurface, at least 3 voxels inside the domain.
std::vector<Vec3d> surfacePoints(const grids::Scene& s, double h, size_t n, double band)
{
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0 + 3 * h, 1.0 - 3 * h);
    std::vector<Vec3d> pts;
    while (pts.size() < n) {
        const Vec3d p(u(rng), u(rng), u(rng));
        if (std::fabs(s.value(p) - s.isovalue) < band && s.gradient(p).length() > 1e-6) pts.push_back(p);
    }
    return pts;
}

stack::Stack prep(const io::Volume& v, gradient::Estimator e, stack::Filter f, int levels)
{
    stack::PrepOptions o;
    o.estimator = e;
    o.smooth.filter = f;
    o.smooth.levels = levels;
    return stack::prepare(v, o).stack;
}

render::Image renderIt(const stack::Stack& s, double step, int levels, double* seconds)
{
    // an isosurface-like ramp on the scene values, so images compare across resolutions
    const render::TransferFunction tf({{0.40, 0.9f, 0.85f, 0.8f, 0.0f}, {0.55, 0.9f, 0.85f, 0.8f, 0.9f}, {1.0, 0.9f, 0.85f, 0.8f, 1.0f}}, "iso");
    render::RenderOptions ro;
    ro.step = step;
    ro.levels = ro.shade.levels = levels;
    render::Scene scene(std::make_shared<const stack::Stack>(s), tf, ro);
    render::CameraOptions co;
    co.width = co.height = 256;
    co.eye = glm::dvec3(0.0, 1.0, 3.6); // fixed, so every size and estimator frames the same
    co.lookat = glm::dvec3(0.0);
    const render::Camera cam(co, scene.worldMin(), scene.worldMax(), glm::dvec3(0, 1, 0));
    render::RenderStats st;
    auto img = render::render(scene, cam, ro, &st);
    if (seconds) *seconds = st.seconds;
    return img;
}

OIIO::ImageBuf toBuf(const render::Image& img)
{
    OIIO::ImageSpec spec(img.width, img.height, 4, OIIO::TypeDesc::FLOAT);
    OIIO::ImageBuf b(spec);
    b.set_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, img.rgba.data());
    return b;
}

} // namespace

int main(int argc, char** argv)
{
    if (argc != 3) { std::fprintf(stderr, "usage: bench_accuracy OUTDIR IMAGEDIR\n"); return 2; }
    openvdb::initialize();
    const std::string out = argv[1], images = argv[2];

    // 1. gradients
    {
        std::ofstream csv(out + "/gradients.csv");
        csv << "scene,size,noise,estimator,mean_deg,p95_deg,max_deg,points,ns_per_voxel\n";
        struct Case { grids::Scene s; int n; };
        std::vector<Case> cases{{grids::marschnerLobb(), 41}, {grids::marschnerLobb(), 81}, {grids::marschnerLobb(), 161},
                                {grids::sphere(), 64}, {grids::torus(), 64}};
        for (const auto& c : cases)
            for (double noise : {0.0, 0.005, 0.01, 0.02, 0.05}) {
                const auto vol = grids::sample(c.s, {c.n, c.n, c.n}, noise);
                const double h = 2.0 / (c.n - 1);
                const auto pts = surfacePoints(c.s, h, 20000, 0.05);
                for (auto e : gradient::allEstimators()) {
                    classify::Options co;
                    co.range = std::array<double, 2>{-1e30, 1e30}; // every voxel: the error is about estimation
                    co.estimatorRadius = gradient::estimatorRadius(e);
                    // (a range covering the background makes every data-box voxel visible)
                    const auto cl = classify::classify(vol, co);
                    Timer t;
                    auto g = gradient::estimate(*cl.density, *cl.normals, vol.dataBox, e);
                    const double ns = 1e9 * t.seconds() / double(cl.normals->activeVoxelCount());
                    std::vector<double> errs;
                    for (const auto& p : pts) {
                        const Vec3d ip = g->worldToIndex(p);
                        const Vec3d ge(openvdb::tools::BoxSampler::sample(g->tree(), ip));
                        errs.push_back(angle(ge, c.s.gradient(p)));
                    }
                    const auto r = summarize(errs);
                    csv << c.s.name << "," << c.n << "," << noise << "," << gradient::estimatorName(e) << "," << r.mean << ","
                        << r.p95 << "," << r.max << "," << r.n << "," << ns << "\n";
                    std::printf("gradients %s %d noise %.3f %-8s mean %.2f p95 %.2f (%.0f ns/voxel)\n", c.s.name.c_str(), c.n,
                                noise, gradient::estimatorName(e).c_str(), r.mean, r.p95, ns);
                }
            }
    }
    // 2. smoothing
    {
        std::ofstream csv(out + "/smoothing.csv");
        csv << "scene,filter,level,sigma_voxels,mean_deg,p95_deg\n";
        const auto sph = grids::sphere(0.6, 0.2);
        const auto sv = grids::sample(sph, {64, 64, 64}, 0.01);
        const auto cube = grids::cube(0.5, 0.06);
        const auto cv = grids::sample(cube, {64, 64, 64});
        for (auto f : {stack::Filter::Gaussian, stack::Filter::Bilateral}) {
            auto s = prep(sv, gradient::Estimator::CD4, f, 5);
            for (size_t l = 0; l < s.levels.size(); ++l) {
                std::vector<double> e;
                for (auto it = s.levels[l]->cbeginValueOn(); it; ++it) {
                    const Vec3d p = s.levels[l]->indexToWorld(it.getCoord());
                    const double v = sph.value(p);
                    if (v < 0.1 || v > 0.9) continue;
                    e.push_back(angle(Vec3d(*it), -p)); // radial, inward: the exact smoothed normal
                }
                const auto r = summarize(e);
                csv << "sphere (1% noise)," << stack::filterName(f) << "," << l << "," << s.info.levelSigmas[l] << "," << r.mean << "," << r.p95 << "\n";
            }
            auto c = prep(cv, gradient::Estimator::CD4, f, 5);
            const double h = cv.density->voxelSize()[0];
            for (size_t l = 0; l < c.levels.size(); ++l) {
                std::vector<double> e;
                for (auto it = c.levels[l]->cbeginValueOn(); it; ++it) {
                    const Vec3d p = c.levels[l]->indexToWorld(it.getCoord());
                    const double v = cube.value(p);
                    if (v < 0.2 || v > 0.8) continue;
                    const Vec3d a(std::fabs(p.x()), std::fabs(p.y()), std::fabs(p.z()));
                    int o[3] = {0, 1, 2};
                    std::sort(o, o + 3, [&](int i, int j) { return a[i] > a[j]; });
                    const double fromEdge = 0.5 - a[o[1]];
                    if (fromEdge < 1.5 * h || fromEdge > 4 * h || a[o[2]] > 0.5 - 6 * h) continue;
                    Vec3d truth(0.0);
                    truth[o[0]] = p[o[0]] > 0 ? -1.0 : 1.0;
                    e.push_back(angle(Vec3d(*it), truth));
                }
                const auto r = summarize(e);
                csv << "cube crease," << stack::filterName(f) << "," << l << "," << c.info.levelSigmas[l] << "," << r.mean << "," << r.p95 << "\n";
            }
        }
    }
    // 3. rendering
    {
        std::ofstream csv(out + "/rendering.csv");
        csv << "scene,size,estimator,levels,step,rmse,psnr,frame_s\n";
        for (const auto& scene : {grids::sphere(0.6, 0.2), grids::marschnerLobb()}) {
            const auto ref = prep(grids::sample(scene, {161, 161, 161}), gradient::Estimator::CD4, stack::Filter::Bilateral, 4);
            const auto refImg = toBuf(renderIt(ref, 0.05, 4, nullptr));
            const int n = scene.name == "sphere" ? 64 : 81;
            const auto vol = grids::sample(scene, {n, n, n});
            for (auto e : gradient::allEstimators()) {
                const auto st = prep(vol, e, stack::Filter::Bilateral, 5);
                for (int levels : {2, 3, 4, 5})
                    for (double step : {2.0, 1.0, 0.5, 0.25, 0.1}) {
                        if (levels != 4 && step != 0.5) continue; // the level sweep at the default step
                        double sec = 0;
                        double best = 1e30;
                        render::Image img;
                        for (int rep = 0; rep < 3; ++rep) { img = renderIt(st, step, levels, &sec); best = std::min(best, sec); }
                        const auto cmp = OIIO::ImageBufAlgo::compare(toBuf(img), refImg, 1e-3, 1e-3);
                        csv << scene.name << "," << n << "," << gradient::estimatorName(e) << "," << levels << "," << step << ","
                            << cmp.rms_error << "," << cmp.PSNR << "," << best << "\n";
                        std::printf("rendering %s %s levels %d step %.2f rmse %.4f psnr %.1f %.4f s\n", scene.name.c_str(),
                                    gradient::estimatorName(e).c_str(), levels, step, cmp.rms_error, cmp.PSNR, best);
                    }
            }
        }
    }
    // 4. stability
    {
        std::ofstream csv(out + "/stability.csv");
        csv << "scene,condition,nan_or_inf_pixels,zero_normals_level0,zero_normals_last,mean_level_angle_deg,coverage\n";
        const char* names[] = {"plateau", "thin-shell", "sheet", "ramp", "step"};
        for (const char* name : names) {
            const auto vol = grids::sample(grids::sceneByName(name), {64, 64, 64}, std::string(name) == "step" ? 0.02 : 0.0);
            const auto s = prep(vol, gradient::Estimator::CD4, stack::Filter::Bilateral, 4);
            auto zeros = [](const openvdb::Vec3SGrid& g) {
                uint64_t z = 0;
                for (auto it = g.cbeginValueOn(); it; ++it) z += (*it == openvdb::Vec3s(0.0f));
                return z;
            };
            for (int cond = 0; cond < 3; ++cond) {
                const char* what[] = {"default view", "light from the camera (n parallel to l)", "grazing (edge-on)"};
                const auto tf = render::TransferFunction::preset("auto", render::ValueFrame::of(s.info.thresholdLo, s.info.p99, s.info.valueMin, s.info.valueMax));
                render::RenderOptions ro;
                if (cond == 1) ro.light = glm::dvec3(0, 0, 1);
                render::Scene scene(std::make_shared<const stack::Stack>(s), tf, ro);
                render::CameraOptions co;
                co.width = co.height = 256;
                if (cond == 2) { co.azimuth = 90.0; co.elevation = 0.0; } // the sheet z = 0 exactly edge-on
                const render::Camera cam(co, scene.worldMin(), scene.worldMax(), glm::dvec3(0, 1, 0));
                const auto img = render::render(scene, cam, ro);
                uint64_t bad = 0;
                double cover = 0;
                for (size_t i = 0; i < img.rgba.size(); ++i) {
                    bad += !std::isfinite(img.rgba[i]);
                    if (i % 4 == 3) cover += img.rgba[i];
                }
                double ang = 0;
                uint64_t n = 0;
                auto a0 = s.levels[0]->getConstAccessor();
                for (auto it = s.levels.back()->cbeginValueOn(); it; ++it) {
                    const auto v0 = a0.getValue(it.getCoord());
                    if (v0 == openvdb::Vec3s(0.0f) || *it == openvdb::Vec3s(0.0f)) continue;
                    ang += angle(Vec3d(*it), Vec3d(v0));
                    ++n;
                }
                csv << name << "," << what[cond] << "," << bad << "," << zeros(*s.levels[0]) << "," << zeros(*s.levels.back()) << ","
                    << (n ? ang / n : 0.0) << "," << cover / (img.width * img.height) << "\n";
                if (cond == 0 || cond == 2)
                    image::writePng(images + "/failure-" + name + (cond == 2 ? "-grazing" : "") + ".png", img, {1, 1, 1});
            }
        }
    }
    return 0;
}
