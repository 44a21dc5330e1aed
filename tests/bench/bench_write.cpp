// bench_write: what writing one frame costs, on one thread (a turntable's write runs beside the
// next frame's render, so its CPU time is what a frame pays). Renders a stack's default frame once
// (exaggerated, mri-brain, exshade-render's framing), then encodes it ROUNDS times with one reused
// image::ImageEncoder, as exshade-render's turntable does, and prints the median time and the size
// of the EXR (half RGBA, ZIP level 1) and of the PNG preview.
// Usage: bench_write STACK.vdb ROUNDS
#include "image/image_io.h"
#include "render/renderer.h"
#include "stack/stack_file.h"
#include <tbb/global_control.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

using namespace exshade;
using namespace exshade::render;

namespace {

template <typename F>
double medianSeconds(int rounds, F&& f)
{
    std::vector<double> s;
    for (int r = 0; r < rounds; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(s.begin(), s.end());
    return s[s.size() / 2];
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 3) {
        std::fprintf(stderr, "usage: bench_write STACK.vdb ROUNDS\n");
        return 2;
    }
    openvdb::initialize();
    const int rounds = std::max(1, std::atoi(argv[2]));
    try {
        auto st = std::make_shared<const stack::Stack>(stack::readStack(argv[1]));
        const auto vf = ValueFrame::of(st->info.thresholdLo, st->info.p99, st->info.valueMin, st->info.valueMax);
        RenderOptions ro;
        ro.model = shading::Model::Exaggerated;
        ro.step = 0.5;
        ro.depthLayer = ro.normalLayer = false;
        ro.levels = ro.shade.levels = int(st->levels.size());
        ro.shade.weights = shading::schemeWeights(shading::kDefaultWeightScheme, st->info.levelSigmas, ro.shade.levels);
        const Scene scene(st, TransferFunction::preset("mri-brain", vf), ro);
        CameraOptions co;
        co.width = co.height = 512;
        const image::Image img = render::render(scene, cameraFor(scene, co), ro);
        const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1); // OpenEXR follows it
        image::ImageEncoder encoder;
        size_t exrBytes = 0, pngBytes = 0;
        const double exr = medianSeconds(rounds, [&] { exrBytes = encoder.exr(img, {}, "bench.exr").size(); });
        const double png = medianSeconds(rounds, [&] { pngBytes = encoder.png(img, {0.18f, 0.18f, 0.18f}, "bench.png").size(); });
        std::printf("bench_write %dx%d, one thread, median of %d: EXR %.2f ms (%zu bytes), PNG preview %.2f ms (%zu bytes)\n",
                    img.width, img.height, rounds, exr * 1e3, exrBytes, png * 1e3, pngBytes);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_write: %s\n", e.what());
        return 1;
    }
    return 0;
}
