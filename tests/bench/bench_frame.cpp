// bench_frame: one frame's render() time, repeated in one process, for A/B of builds.
// exshade-render --verbose times a frame to the millisecond, in a process that has just loaded the
// stack; this loads it once, builds the scene once, and renders the same frame ROUNDS times,
// printing the median and the fastest in microseconds. Run two builds' copies alternately
// (tests/bench/ab_frame.sh does, comparing each process's fastest frame): the machine drifts, so
// only ratios of interleaved runs mean anything.
// Usage: bench_frame STACK.vdb TF SHADING THREADS ROUNDS [vtk|default]
//   TF: a transfer function argument (a preset name or a JSON file); SHADING: none, lit, toon or
//   exaggerated; vtk: VTK's camera of bench_peers.py (default: exshade's framing).
//   EXSHADE_TERMINATION (optional): the early-termination opacity (--termination; default exshade-render's).
#include "tests/bench/vtk_ground.h"
#include "render/renderer.h"
#include "stack/stack_file.h"
#include <tbb/global_control.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace exshade;
using namespace exshade::render;

int main(int argc, char** argv)
{
    if (argc < 6) {
        std::fprintf(stderr, "usage: bench_frame STACK.vdb TF SHADING THREADS ROUNDS [vtk|default]\n");
        return 2;
    }
    openvdb::initialize();
    const std::string shading = argv[3];
    const int threads = std::max(1, std::atoi(argv[4])), rounds = std::max(1, std::atoi(argv[5]));
    const bool vtkCamera = argc > 6 && std::string(argv[6]) == "vtk";
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    try {
        auto st = std::make_shared<const stack::Stack>(stack::readStack(argv[1]));
        const auto vf = ValueFrame::of(st->info.thresholdLo, st->info.p99, st->info.valueMin, st->info.valueMax);
        const auto tf = TransferFunction::fromArgument(argv[2], vf);
        RenderOptions ro; // exshade-render's defaults, as its CLI resolves them
        ro.model = shading::parseModel(shading);
        ro.step = 0.5;
        if (const char* e = std::getenv("EXSHADE_TERMINATION")) ro.termination = std::atof(e); // validated by Scene
        ro.depthLayer = ro.normalLayer = false; // exshade-render without --depth and --normals
        ro.levels = ro.shade.levels = int(st->levels.size());
        ro.shade.weights = shading::schemeWeights(shading::kDefaultWeightScheme, st->info.levelSigmas, ro.shade.levels);
        const Scene scene(st, tf, ro);
        CameraOptions co;
        co.width = co.height = 512;
        if (vtkCamera) bench::useVtkGround(co); // VTK's ground (bench_peers.py)
        const Camera cam = cameraFor(scene, co);
        std::vector<double> us;
        for (int r = 0; r < rounds; ++r) {
            const auto t0 = std::chrono::steady_clock::now();
            const image::Image img = render::render(scene, cam, ro);
            us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
            if (img.rgba.empty()) return 1;
        }
        std::sort(us.begin(), us.end());
        std::printf("%s %s %d thread(s): median %.0f us, fastest %.0f us, %d rounds\n", argv[0], shading.c_str(), threads,
                    us[us.size() / 2], us.front(), rounds);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_frame: %s\n", e.what());
        return 1;
    }
    return 0;
}
