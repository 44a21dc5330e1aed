// bench_compact: bytes against image error over the compact-stack choices (docs/ACCURACY.md,
// "Compact stacks"). For each volume (Colin27, the CT head, a 64^3 sphere) and each choice — the
// full-resolution float layout, half normals only, and levels coarsened with ratio R (level i's
// voxel at most sigma_i / R) — it preps the volume, writes the stack (its bytes on disk), reads it
// back (so half precision is what is rendered) and renders 512x512 frames (exaggerated and lit,
// three azimuths, each tool default otherwise) against the full-resolution stack's frames:
// the RMS over covered pixels and the 99.9th percentile of the largest channel difference
// (image/difference.h). Prints CSV (one row a frame) and a summary (the worst frame of each choice).
// Usage: bench_compact [CT_RAW]   (CT_RAW: the CT head's matrix.dat, docs/VOLUMES.md; skipped without)
#include "grids/scenes.h"
#include "image/difference.h"
#include "render/renderer.h"
#include "stack/prepare.h"
#include "stack/stack_file.h"
#include <openvdb/openvdb.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sys/stat.h>
#include <functional>
#include <string>
#include <vector>

using namespace exshade;

namespace {

struct Choice {
    std::string name;
    bool full;
    double ratio, bound;
};

struct Frame {
    std::string model;
    double azimuth;
    render::Image image;
};

std::vector<Frame> frames(const std::shared_ptr<const stack::Stack>& st)
{
    std::vector<Frame> out;
    const auto tf = render::TransferFunction::preset(
        "auto", render::ValueFrame::of(st->info.thresholdLo, st->info.p99, st->info.valueMin, st->info.valueMax));
    for (const auto model : {shading::Model::Exaggerated, shading::Model::Lit}) {
        render::RenderOptions ro;
        ro.model = model;
        ro.levels = ro.shade.levels = int(st->levels.size());
        ro.shade.weights = shading::schemeWeights(shading::kDefaultWeightScheme, st->info.levelSigmas, ro.shade.levels);
        ro.normalLayer = ro.depthLayer = false;
        const render::Scene scene(st, tf, ro);
        for (const double az : {0.0, 120.0, 240.0}) {
            render::CameraOptions co;
            co.azimuth = az;
            out.push_back({shading::modelName(model), az, render::render(scene, render::cameraFor(scene, co), ro)});
        }
    }
    return out;
}

} // namespace

int main(int argc, char** argv)
{
    openvdb::initialize();
    const std::string dir = "/tmp/bench_compact." + std::to_string(getpid());
    ::mkdir(dir.c_str(), 0755);
    struct Input {
        std::string name;
        std::function<io::Volume()> load;
    };
    std::vector<Input> inputs;
    inputs.push_back({"colin27", [] { return io::importVolume("/usr/share/mricron/templates/ch2bet.nii.gz", {}); }});
    if (argc > 1) {
        const std::string raw = argv[1];
        inputs.push_back({"ct-head", [raw] {
                              io::ImportOptions o;
                              o.dims = std::array<int, 3>{256, 256, 108};
                              o.type = io::RawType::I16;
                              o.spacing = {0.9570312, 0.9570312, 1.5};
                              o.spacingGiven = true;
                              o.up = std::array<double, 3>{0, 0, 1};
                              return io::importVolume(raw, o);
                          }});
    }
    inputs.push_back({"sphere", [] { return grids::sample(grids::sphere(0.6, 0.3), {64, 64, 64}); }});
    // the default (ratio 1, bound 3 degrees), half normals alone, and coarsening by the ratio alone
    const std::vector<Choice> choices = {{"full", true, 1.0, 180.0},    {"half", false, 64.0, 180.0},
                                         {"default", false, stack::kCoarseRatio, stack::kCoarseBound},
                                         {"r2", false, 2.0, 180.0},    {"r1", false, 1.0, 180.0},
                                         {"r0.5", false, 0.5, 180.0}};
    std::printf("volume,choice,bytes,bytes_per_normal_voxel,prep_s,model,azimuth,rms,p999,max\n");
    std::vector<std::string> summary;
    for (const auto& in : inputs) {
        const io::Volume v = in.load();
        std::vector<Frame> reference;
        for (const auto& c : choices) {
            stack::PrepOptions po;
            po.fullResolution = c.full;
            po.coarseRatio = c.ratio;
            po.coarseBound = c.bound;
            const auto t0 = std::chrono::steady_clock::now();
            auto r = stack::prepare(v, po);
            const double prepSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const std::string path = dir + "/" + in.name + "-" + c.name + ".vdb";
            stack::writeStack(path, r.stack);
            struct stat sb;
            ::stat(path.c_str(), &sb);
            const double normals = double(r.stack.levels[0]->activeVoxelCount());
            stack::StackReadOptions ro;
            ro.gradient = false;
            auto st = std::make_shared<const stack::Stack>(stack::readStack(path, ro));
            std::remove(path.c_str());
            auto f = frames(st);
            if (c.full) reference = f;
            double worstRms = 0, worstP = 0;
            for (size_t i = 0; i < f.size(); ++i) {
                const auto d = image::difference(f[i].image, reference[i].image);
                worstRms = std::max(worstRms, d.rms);
                worstP = std::max(worstP, d.p999);
                std::printf("%s,%s,%lld,%.2f,%.3f,%s,%g,%.6f,%.6f,%.6f\n", in.name.c_str(), c.name.c_str(),
                            (long long)sb.st_size, double(sb.st_size) / normals, prepSeconds, f[i].model.c_str(),
                            f[i].azimuth, d.rms, d.p999, d.max);
            }
            char line[256];
            std::snprintf(line, sizeof line, "%-8s %-5s %7.1f MiB %6.2f B/voxel  worst frame: RMS %.5f, p99.9 %.4f",
                          in.name.c_str(), c.name.c_str(), double(sb.st_size) / 1048576.0, double(sb.st_size) / normals,
                          worstRms, worstP);
            summary.push_back(line);
            std::fflush(stdout);
        }
    }
    ::rmdir(dir.c_str());
    std::printf("\n");
    for (const auto& s : summary) std::printf("# %s\n", s.c_str());
    return 0;
}
