// exshade/tools/exshade-render/render_ranks.cpp — exshade-render under mpirun: a partitioned stack
// rendered over the ranks (distributed/render.h); rank 0 writes each frame and prints.
#include "tools/exshade-render/render_tool.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/tool.h"
#include "distributed/render.h"
#include <cstdio>
#include <optional>

namespace exshade::tools::render {

namespace renderer = exshade::render;

int runDistributed(const Cli& given, const distributed::World& world)
{
    Cli cli = given;
    const bool root = world.rank() == 0;
    distributed::step(world, [&] {
        if (cli.repeat > 1) throw UsageError("--repeat: not under mpirun (benchmark one process)");
        if (!cli.grid.empty()) throw UsageError("--grid applies to a plain .vdb, and under mpirun the input is a partitioned stack");
        distributed::PartitionedScene::validate(cli.render); // before any part is read
        checkImageMemory(cli.camera); // (on every rank: each holds a frame of sums a part)
        if (!root) return;
        requireDirectoryFor(cli.output);
        if (!cli.preview.empty()) requireDirectoryFor(cli.preview);
    });
    Timer t;
    distributed::PartitionedScene scene(world, cli.input);
    const double loadSeconds = double(world.maximum(uint64_t(t.seconds() * 1e6))) / 1e6;
    std::optional<renderer::TransferFunction> transfer;
    distributed::step(world, [&] {
        cli.render = renderOptionsFor(cli, scene.stack());
        cli.render.progress = root && !cli.quiet;
        transfer = transferFunctionFor(cli, scene.stack());
    });
    const renderer::TransferFunction& tf = *transfer;
    t.reset();
    scene.build(tf, cli.render);
    const double buildSeconds = double(world.maximum(uint64_t(t.seconds() * 1e6))) / 1e6;

    const int frames = std::max(1, cli.turntable);
    for (int f = 0; f < frames; ++f) {
        auto cam = cli.camera;
        if (cli.turntable) cam.azimuth += 360.0 * f / frames;
        const std::string out = cli.turntable ? frameName(cli.output, f) : cli.output;
        const renderer::Camera camera = scene.camera(cam);
        t.reset();
        distributed::FrameStats fs;
        const image::Image img = scene.render(camera, cli.render, 0, &fs);
        const double frameSeconds = t.seconds();
        const uint64_t samples = world.sum(fs.render.samples), shaded = world.sum(fs.render.shaded);
        const double renderSeconds = double(world.maximum(uint64_t(fs.render.seconds * 1e6))) / 1e6;
        const uint64_t sentMax = world.maximum(fs.composite.bytesSent), sentAll = world.sum(fs.composite.bytesSent);
        t.reset();
        distributed::step(world, [&] {
            if (!root) return;
            image::writeExr(out, img, exrOptionsFor(cli, cli.render, tf, scene.stack(), cam, camera));
            if (!cli.preview.empty())
                image::writePng(cli.turntable ? frameName(cli.preview, f) : cli.preview, img, cli.background);
        });
        const double writeSeconds = t.seconds();
        const uint64_t peak = world.maximum(peakMemoryBytes());
        if (!root || !cli.verbose) continue;
        std::printf("exshade-render: %s -> %s (%dx%d, %s, tf %s, step %g), %d rank(s), %zu part(s)\n", cli.input.c_str(),
                    out.c_str(), cam.width, cam.height, shading::modelName(cli.render.model).c_str(), tf.name().c_str(),
                    cli.render.step, world.size(), scene.partCount());
        const auto e = camera.eye();
        const glm::dvec3 look = camera.lookat(), up = camera.up();
        std::printf("  camera  eye %.6g,%.6g,%.6g lookat %.6g,%.6g,%.6g up %.6g,%.6g,%.6g fov %g\n", e.x, e.y, e.z,
                    look.x, look.y, look.z, up.x, up.y, up.z, cam.fov);
        if (f == 0) {
            std::printf("  load    %8.3f s  (the slowest rank's parts)\n", loadSeconds);
            std::printf("  build   %8.3f s  (the slowest rank's scenes)\n", buildSeconds);
        }
        std::printf("  frame   %8.4f s  (render the parts and composite, rank 0's clock)\n", frameSeconds);
        std::printf("  render  %8.4f s  the slowest rank's parts; %.2f M samples (%.2f M shaded) over all\n", renderSeconds,
                    samples / 1e6, shaded / 1e6);
        std::printf("  composite %6.4f s exchange, %.4f s composite, %.4f s gather (rank 0); sent %.2f MiB the most "
                    "of a rank, %.2f MiB in all\n",
                    fs.composite.exchangeSeconds, fs.composite.compositeSeconds, fs.composite.gatherSeconds,
                    sentMax / 1048576.0, sentAll / 1048576.0);
        std::printf("  write   %8.3f s\n", writeSeconds);
        std::printf("  peak    %8.1f MiB  (the largest rank's)\n", peak / 1048576.0);
    }
    return 0; // (no exitDone: MPI finalizes as the world goes)
}

} // namespace exshade::tools::render
