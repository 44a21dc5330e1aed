// bench_write: what writing one frame costs, on one thread (a turntable's write runs beside the
// next frame's render, so its CPU time is what a frame pays). Resolves `exshade-render STACK -o
// bench.exr --preview bench.png [ARGS...]` with the tool's own parser and option resolution,
// renders that frame once, then encodes it ROUNDS times with one reused image::ImageEncoder, as
// the tool's turntable does (the EXR with the tool's attributes), and prints the median time and
// the size of the EXR and of the PNG preview.
// Usage: bench_write STACK.vdb ROUNDS [exshade-render options...]
#include "image/image_io.h"
#include "stack/load.h"
#include "tools/exshade-render/render_tool.h"
#include <tbb/global_control.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace exshade;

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
        std::fprintf(stderr, "usage: bench_write STACK.vdb ROUNDS [exshade-render options...]\n");
        return 2;
    }
    openvdb::initialize();
    const int rounds = std::max(1, std::atoi(argv[2]));
    try {
        std::vector<std::string> words{"exshade-render", argv[1], "-o", "bench.exr", "--preview", "bench.png"};
        for (int i = 3; i < argc; ++i) words.push_back(argv[i]);
        std::vector<char*> args;
        for (auto& w : words) args.push_back(w.data());
        const tools::render::Cli cli = tools::render::parse(int(args.size()), args.data());
        const auto st = stack::loadForRendering(cli.input, cli.grid, true);
        const render::RenderOptions ro = tools::render::renderOptionsFor(cli, *st);
        const render::TransferFunction tf = tools::render::transferFunctionFor(cli, *st);
        const render::Scene scene(st, tf, ro);
        const render::Camera camera = render::cameraFor(scene, cli.camera);
        const image::Image img = render::render(scene, camera, ro);
        const image::ExrOptions exr = tools::render::exrOptionsFor(cli, ro, tf, *st, cli.camera, camera);
        const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1); // OpenEXR follows it
        image::ImageEncoder encoder;
        size_t exrBytes = 0, pngBytes = 0;
        const double exrSeconds = medianSeconds(rounds, [&] { exrBytes = encoder.exr(img, exr, cli.output).size(); });
        const double pngSeconds = medianSeconds(rounds, [&] { pngBytes = encoder.png(img, cli.background, cli.preview).size(); });
        std::printf("bench_write %dx%d, one thread, median of %d: EXR %.2f ms (%zu bytes), PNG preview %.2f ms (%zu bytes)\n",
                    img.width, img.height, rounds, exrSeconds * 1e3, exrBytes, pngSeconds * 1e3, pngBytes);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_write: %s\n", e.what());
        return 1;
    }
    return 0;
}
