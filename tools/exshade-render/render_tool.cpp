// exshade/tools/exshade-render/render_tool.cpp — exshade-render: ray-march a stack (or any .vdb
// float grid) with empty-space skipping and unlit, lit, toon or exaggerated shading; write EXR and
// an optional PNG preview. Thin shell over exshade::render, exshade::image and exshade::stack.
// A turntable's frames alternate between two images: frame f + 1 is rendered while frame f is
// written on another thread (one write in flight at most; its error is rethrown here).
#include "tools/exshade-render/render_tool.h"
#include "common/error.h"
#include "common/parse.h"
#include "common/progress.h"
#include "common/tool.h"
#include "image/frame_attributes.h"
#include "io/vdb_file.h"
#include "stack/load.h"
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <future>
#include <memory>

namespace exshade::tools::render {

namespace renderer = exshade::render; // `render` here names this tool

namespace {

glm::dvec3 vec3(const std::string& opt, const std::string& text)
{
    auto v = parseDoubleList(opt, text, 3);
    return {v[0], v[1], v[2]};
}

std::string vec3Text(const glm::dvec3& v)
{
    return cli::formatNumber(v.x) + "," + cli::formatNumber(v.y) + "," + cli::formatNumber(v.z);
}

} // namespace

cli::CommandLine commandLine(Cli& c)
{
    auto& r = c.render;
    auto& sp = c.render.shade;
    auto& cam = c.camera;
    cli::CommandLine cl("exshade-render", "exshade-render INPUT -o OUT.exr [options]",
        "Renders a stack from exshade-prep (or any volume exshade-prep reads -- .vdb with a float grid,\n"
        "NIfTI-1, NRRD -- whose gradients are then computed at load with exshade-prep's defaults) by ray\n"
        "marching with hierarchical empty-space skipping.");

    cl.section("shading");
    cl.option("--shading", "M", shading::modelNames(), [&r](const std::string& v) { r.model = shading::parseModel(v); },
              shading::modelName(r.model));
    cl.choices(cli::CommandLine::splitChoices(shading::modelNames()));
    cl.number("--exaggeration", "A", "soft-toon gain a of the scale terms and of toon shading", sp.exaggeration, 1e-3, 1000);
    cl.number("--level", "I", "lit and toon: shade with normal level I; level 0 is the gradient", r.level, 0, shading::kMaxLevels - 1);
    cl.option("--levels", "N", "normal levels used by exaggerated shading",
              [&c](const std::string& v) { c.levels = int(parseInt("--levels", v, 1, shading::kMaxLevels)); },
              "all in the stack");
    cl.option("--weights", "K0,K1,...", "scale-term weights k_i, one per level pair", [&c](const std::string& v) {
        const size_t n = size_t(std::count(v.begin(), v.end(), ',')) + 1;
        c.weights = parseDoubleList("--weights", v, n, 0.0, 1e6);
    }, "by --weight-scheme");
    cl.option("--weight-scheme", "S", shading::weightSchemeNames() + ": k_i proportional to sigma_{i+1}^p",
              [&c](const std::string& v) { c.weightScheme = shading::parseWeightScheme(v); },
              shading::weightSchemeName(c.weightScheme));
    cl.choices(cli::CommandLine::splitChoices(shading::weightSchemeNames()));
    cl.number("--detail", "G", "weight of the scale terms' mean against the base coat's", sp.detailGain, 0.0, 1e6);
    cl.number("--base-weight", "K", "weight k_b of the base coat against the detail's G, > 0", sp.baseWeight, 1e-6, 1e6);
    cl.number("--base-exaggeration", "A", "gain a_b of the base coat (1 is a cosine, lit-like)", sp.baseExaggeration, 1e-3, 1000);
    cl.option("--light-projection", "P", "unit|raw: the projected light l_{i+1} rescaled to unit length (eq. 3's hat) "
                                         "or as eq. 4 gives it",
              [&sp](const std::string& v) {
                  if (v != "unit" && v != "raw") throw UsageError("--light-projection: unit|raw, not '" + v + "'");
                  sp.normalizeLight = v == "unit";
              }, sp.normalizeLight ? "unit" : "raw");
    cl.choices({"unit", "raw"});
    cl.option("--combine", "C", shading::combineNames() + ": detail added to the base coat's shade and bent smoothly "
                                "toward black or white where it would leave them (never clips), or added and clamped, "
                                "or both divided by k_b + G",
              [&sp](const std::string& v) { sp.combine = shading::parseCombine(v); }, shading::combineName(sp.combine));
    cl.choices(cli::CommandLine::splitChoices(shading::combineNames()));
    cl.option("--focus", "X,Y,Z", "point of interest (world): detail falls off away from it",
              [&r](const std::string& v) { r.focus = vec3("--focus", v); }, "none");
    cl.option("--focus-radius", "R", "the falloff's sigma, world units",
              [&c](const std::string& v) { c.focusRadius = parseDouble("--focus-radius", v, 1e-12, 1e12); },
              "a quarter of the volume's size");
    cl.number("--ambient", "F", "shade floor in [0,1)", sp.ambient, 0.0, 0.999);
    cl.option("--light", "X,Y,Z", "direction to the light in camera space",
              [&r](const std::string& v) { r.light = vec3("--light", v); }, vec3Text(r.light) + ": upper left");

    cl.section("transfer function");
    std::string presets;
    for (const auto& p : renderer::TransferFunction::presetNames()) presets += (presets.empty() ? "" : "|") + p;
    cl.text("--tf", "PRESET|FILE", presets + ", or a .json file (exshade's or a ParaView colour-map export)", c.tf);
    cl.choices(renderer::TransferFunction::presetNames()); // a file is a value too, not a choice

    cl.section("marching");
    cl.number("--step", "S", "sample spacing in voxels", r.step, 0.01, 16);
    cl.flag("--no-skip", "march every sample (no empty-space skipping)", [&r] { r.skip = false; });
    cl.number("--termination", "A", "early ray termination: a ray stops once its opacity reaches A, in (0.5, 1] (1: "
                                    "only where it is fully opaque; what it leaves out is at most 1 - A of a pixel)",
              r.termination, 0.5, 1.0);
    cl.number("--threads", "N", "worker threads, 0 = all cores", c.threads, 0, 1024);

    cl.section("camera");
    cl.option("--res", "W,H", "image size", [&cam](const std::string& v) {
        const auto d = parseIntList("--res", v, 2, 1, 16384);
        cam.width = int(d[0]);
        cam.height = int(d[1]);
    }, std::to_string(cam.width) + "," + std::to_string(cam.height));
    cl.number("--fov", "DEG", "vertical field of view", cam.fov, 0.5, 170);
    cl.flag("--ortho", "orthographic projection", cam.orthographic);
    cl.option("--view", "V", renderer::viewNames() + ": the side the eye looks from, in the volume's anatomical frame "
                                     "(NIfTI sform/qform, NRRD space; docs/FRAMES.md); the default there is left, "
                                     "superior up, and a named view sets --elevation to 0 unless given",
              [&cam](const std::string& v) { cam.view = renderer::parseView(v); });
    cl.choices(cli::CommandLine::splitChoices(renderer::viewNames()));
    cl.number("--azimuth", "DEG", "orbit angle about the view's up axis", cam.azimuth, -3600, 3600);
    cl.option("--elevation", "DEG", "orbit angle above the equator", [&c](const std::string& v) {
        c.camera.elevation = parseDouble("--elevation", v, -90, 90);
        c.elevationGiven = true;
    }, cli::formatNumber(cam.elevation));
    cl.option("--distance", "D", "eye distance from the centre, world units",
              [&cam](const std::string& v) { cam.distance = parseDouble("--distance", v, 1e-9, 1e12); }, "frames the volume");
    cl.option("--eye", "X,Y,Z", "an explicit camera: the eye (world space)",
              [&cam](const std::string& v) { cam.eye = vec3("--eye", v); });
    cl.option("--lookat", "X,Y,Z", "an explicit camera: the point looked at (world space)",
              [&cam](const std::string& v) { cam.lookat = vec3("--lookat", v); });
    cl.option("--up", "X,Y,Z", "an explicit camera: the up direction (world space; non-zero and not along the "
                               "viewing direction)",
              [&cam](const std::string& v) { cam.up = vec3("--up", v); });
    cl.option("--turntable", "N", "N frames around the volume: OUT_0000.exr ...",
              [&c](const std::string& v) { c.turntable = int(parseInt("--turntable", v, 1, 10000)); });

    cl.section("output");
    cl.text("-o,--output", "FILE.exr", "the EXR to write: linear, premultiplied (required; for an 8-bit sRGB picture "
                                       "use --preview FILE.png)", c.output);
    cl.text("--preview", "FILE.png", "an sRGB preview over the background", c.preview);
    cl.option("--background", "R,G,B", "preview background, linear (middle grey: white rims and dark shading both show)", [&c](const std::string& v) {
        const auto d = parseDoubleList("--background", v, 3, 0.0, 1.0);
        c.background = {float(d[0]), float(d[1]), float(d[2])};
    }, vec3Text({c.background[0], c.background[1], c.background[2]}));
    cl.flag("--float", "float pixels (default: half)", c.exr.floatPixels);
    cl.flag("--depth", "add a Z layer (opacity-weighted distance from the eye)", c.exr.depth);
    cl.flag("--normals", "add an N layer (world-space shading normal)", c.exr.normal);
    cl.flag("--layers", "exaggerated: add the composited terms as layers albedo, scale0 .., base (RGB each) and "
                        "their coefficients as attributes, so a compositor can re-weight them: "
                        "RGB = offset*albedo + sum_j coef_j*layer_j (exact with --combine normalize, and with clamp "
                        "where nothing clips; soft bends the terms' sum)",
            r.termLayers);
    cl.text("--grid", "NAME", "plain .vdb input (not a stack): the float grid", c.grid, "the first");
    cl.flag("--verbose", "print load, build, render and write times and samples per second", c.verbose);
    cl.flag("--quiet", "print nothing but errors", c.quiet);
    cl.helpFlag("-h,--help", "this text");
    cl.section("developer (benchmarks and tests; the image is the same)");
    cl.option("--repeat", "N", "render each frame N times in this process and write the last (benchmarking: with "
                               "--verbose, render is the median of the renders after the first, as a renderer's later "
                               "frames are timed, and first is the first, which in a fresh process also faults in its image's memory)",
              [&c](const std::string& v) { c.repeat = int(parseInt("--repeat", v, 1, 1000)); });
    cl.option("--brick-budget", "MIB", "the most memory the density bricks may take (default 512); over it the "
                                       "marcher gathers each leaf's block as it enters it: the same image, more work",
              [&r](const std::string& v) { r.brickBytes = size_t(parseInt("--brick-budget", v, 0, 1 << 20)) << 20; });
    return cl;
}

Cli parse(int argc, char** argv)
{
    Cli c;
    for (int i = 0; i < argc; ++i) c.commandLine += (i ? " " : "") + std::string(argv[i]);
    auto cl = commandLine(c);
    std::vector<std::string> inputs;
    if (!cl.parse(argc, argv, inputs)) {
        c.help = cl.help();
        return c;
    }
    if (inputs.size() > 1) throw UsageError("more than one input given ('" + inputs[0] + "' and '" + inputs[1] + "')");
    if (!inputs.empty()) c.input = inputs[0];
    if (c.input.empty()) throw UsageError("no input given (see --help)");
    if (c.output.empty()) throw UsageError("no output given: -o OUT.exr");
    if (c.quiet && c.verbose) throw UsageError("--quiet and --verbose exclude each other");
    if (c.camera.eye && c.turntable) throw UsageError("--turntable orbits: it excludes --eye");
    if (c.focusRadius && !c.render.focus) throw UsageError("--focus-radius needs --focus");
    {
        // -o writes what its extension means: EXR only (an 8-bit PNG of linear, premultiplied
        // values would be read as sRGB with straight alpha: a dark, wrong picture)
        const std::string& o = c.output;
        const auto dot = o.rfind('.');
        std::string ext = dot == std::string::npos ? "" : o.substr(dot);
        for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
        if (ext != ".exr")
            throw UsageError("-o " + o + ": the output is an OpenEXR file (linear, premultiplied) and must end in .exr; "
                             "for an sRGB picture add --preview FILE.png");
    }
    c.render.normalLayer = c.exr.normal; // the N and Z layers are computed only when written
    c.render.depthLayer = c.exr.depth;
    c.render.validate();                  // the model's options together, before any file is read
    if (c.camera.view && !c.elevationGiven) c.camera.elevation = 0.0; // a named view is canonical
    c.camera.validate();
    return c;
}

std::string frameName(const std::string& path, int i)
{
    const auto dot = path.rfind('.');
    char num[16];
    std::snprintf(num, sizeof num, "_%04d", i);
    return dot == std::string::npos ? path + num : path.substr(0, dot) + num + path.substr(dot);
}

namespace {

/// The EXR attributes of a frame: the parameters it was rendered with and the camera it was seen by.
image::FrameFacts frameFacts(const Cli& cli, const renderer::RenderOptions& opts, const renderer::TransferFunction& tf, const stack::Stack& st,
                             const renderer::CameraOptions& cam, const renderer::Camera& camera)
{
    const auto& sp = opts.shade;
    const auto array = [](const glm::dvec3& v) { return std::array<double, 3>{v.x, v.y, v.z}; };
    image::FrameFacts facts;
    facts.commandLine = cli.commandLine;
    facts.shading = shading::modelName(opts.model);
    facts.transferFunction = tf.name();
    facts.step = opts.step;
    facts.termination = opts.termination;
    facts.exaggeration = sp.exaggeration;
    facts.levels = sp.levels;
    if (opts.model == shading::Model::Lit || opts.model == shading::Model::Toon)
        facts.level = opts.level;
    if (opts.termLayers) {
        // the combination's weights: the layers rebuild the image as offset*albedo +
        // sum_j coef_j*layer_j exactly with --combine normalize (with --focus the scale
        // layers hold the terms after the falloff, so the same coefficients apply)
        const shading::Combination k = shading::combination(sp);
        image::FrameFacts::Layers layers;
        layers.combine = shading::combineName(sp.combine);
        layers.offset = k.offset;
        layers.coefs.assign(k.coef, k.coef + sp.levels);
        facts.layers = std::move(layers);
    }
    facts.source = cli.input;
    facts.frame = st.info.frame;
    facts.frameSource = st.info.frameSource;
    facts.view = camera.viewLabel();
    facts.azimuth = cam.azimuth;
    facts.elevation = cam.elevation;
    facts.eye = array(camera.eye());
    facts.lookat = array(camera.lookat());
    facts.up = array(camera.up());
    facts.version = EXSHADE_VERSION;
    return facts;
}

/// What --verbose says of a frame, once its write is done.
struct FrameReport {
    int frame = 0;
    std::string out;
    renderer::CameraOptions cam;
    renderer::Camera camera;
    renderer::RenderStats stats;
    double firstSeconds = 0.0;
};

} // namespace

renderer::RenderOptions renderOptionsFor(const Cli& cli, const stack::Stack& st)
{
    renderer::RenderOptions o = cli.render;
    auto& sp = o.shade;
    o.levels = sp.levels = cli.levels.value_or(int(st.levels.size()));
    o.SceneOptions::validateFor(st); // --levels and --level against the stack, before --weights' count
    if (cli.weights) {
        if (int(cli.weights->size()) != std::max(1, sp.levels - 1))
            throw UsageError("--weights needs " + std::to_string(std::max(1, sp.levels - 1)) + " values (one per level pair)");
        for (size_t i = 0; i < cli.weights->size(); ++i) sp.weights[i] = float((*cli.weights)[i]);
    } else {
        sp.weights = shading::schemeWeights(cli.weightScheme, st.info.levelSigmas, sp.levels);
    }
    o.progress = !cli.quiet;
    o.focusRadius = cli.focusRadius.value_or(0.0); // 0: the default, resolved per scene
    o.validate(); // the weights and focus radius just set (the rest was checked in parse)
    return o;
}

renderer::TransferFunction transferFunctionFor(const Cli& cli, const stack::Stack& st)
{
    return renderer::TransferFunction::fromArgument(
        cli.tf, renderer::ValueFrame::of(st.info.thresholdLo, st.info.p99, st.info.valueMin, st.info.valueMax));
}

image::ExrOptions exrOptionsFor(const Cli& cli, const renderer::RenderOptions& options, const renderer::TransferFunction& tf,
                                const stack::Stack& st, const renderer::CameraOptions& cam, const renderer::Camera& camera)
{
    auto exr = cli.exr;
    exr.attributes = image::frameAttributes(frameFacts(cli, options, tf, st, cam, camera));
    return exr;
}

void checkImageMemory(const exshade::render::CameraOptions& camera)
{
    // the float RGBA, depth and normal buffers (at most), and a copy to write
    const double need = double(camera.width) * double(camera.height) * 32.0 * 2.0;
    const double limit = double(io::memoryLimitBytes());
    if (need > limit)
        throw UsageError("--res " + std::to_string(camera.width) + "," + std::to_string(camera.height) +
                         ": the image needs about " + std::to_string(int64_t(need / 1048576.0)) + " MiB, more than the " +
                         std::to_string(int64_t(limit / 1048576.0)) + " MiB limit (physical memory, or EXSHADE_MEMORY_LIMIT_MB)");
}

int run(const Cli& given)
{
    if (!given.help.empty()) { std::fputs(given.help.c_str(), stdout); return 0; }
    Cli cli = given;
    openvdb::initialize();
    const ThreadLimit threads(cli.threads);
    requireDirectoryFor(cli.output);
    if (!cli.preview.empty()) requireDirectoryFor(cli.preview);
    checkImageMemory(cli.camera);

    Timer t;
    const std::shared_ptr<stack::Stack> shared = stack::loadForRendering(cli.input, cli.grid, cli.quiet);
    const stack::Stack& st = *shared;
    const double loadSeconds = t.seconds();

    cli.render = renderOptionsFor(cli, st);
    const auto tf = transferFunctionFor(cli, st);
    t.reset();
    const renderer::Scene scene(shared, tf, cli.render);
    const double buildSeconds = t.seconds();

    const auto report = [&](const FrameReport& r, double writeSeconds) {
        const auto& cam = r.cam;
        const auto& camera = r.camera;
        const auto& rs = r.stats;
        std::printf("exshade-render: %s -> %s (%dx%d, %s, tf %s, step %g)\n", cli.input.c_str(), r.out.c_str(),
                    cam.width, cam.height, shading::modelName(cli.render.model).c_str(), tf.name().c_str(),
                    cli.render.step);
        const auto e = camera.eye();
        const glm::dvec3 look = camera.lookat();
        const glm::dvec3 up = camera.up();
        std::printf("  frame   %s (%s), view %s\n", st.info.frame.c_str(), st.info.frameSource.c_str(),
                    camera.viewLabel().c_str());
        std::printf("  camera  eye %.6g,%.6g,%.6g lookat %.6g,%.6g,%.6g up %.6g,%.6g,%.6g fov %g\n", e.x, e.y, e.z,
                    look.x, look.y, look.z, up.x, up.y, up.z, cam.fov);
        if (r.frame == 0) {
            std::printf("  load    %8.3f s\n", loadSeconds);
            std::printf("  build   %8.3f s  (skipping tree and normal pack for this transfer function)\n", buildSeconds);
        }
        if (cli.repeat > 1)
            std::printf("  first   %8.4f s  (the first of %d renders; render: the median of the other %d)\n",
                        r.firstSeconds, cli.repeat, cli.repeat - 1);
        std::printf("  render  %8.4f s  %.2f M samples (%.2f M shaded), %.1f M samples/s, %llu jumps\n",
                    rs.seconds, rs.samples / 1e6, rs.shaded / 1e6, rs.samples / 1e6 / std::max(rs.seconds, 1e-9),
                    (unsigned long long)rs.jumps);
        std::printf("  write   %8.3f s\n", writeSeconds);
    };

    // frame f renders into images[f % 2] while frame f - 1 is written from the other one; the
    // write in flight is waited for (its error rethrown) before the next one starts, and by the
    // future's destructor when a render throws, so an image (or the encoder, declared before the
    // future so it outlives it) is never reused or freed under it
    std::array<renderer::Image, 2> images;
    image::ImageEncoder encoder;  ///< the writes' memory, reused frame to frame (one write in flight)
    std::future<double> writing; ///< the write in flight: the seconds it took
    std::optional<FrameReport> written; ///< its frame
    const auto finishWrite = [&] {
        if (!writing.valid()) return;
        const double writeSeconds = writing.get();
        if (cli.verbose) report(*written, writeSeconds);
        written.reset();
    };
    const int frames = std::max(1, cli.turntable);
    for (int f = 0; f < frames; ++f) {
        auto cam = cli.camera;
        if (cli.turntable) cam.azimuth += 360.0 * f / frames;
        const std::string out = cli.turntable ? frameName(cli.output, f) : cli.output;
        FrameReport r{f, out, cam, renderer::cameraFor(scene, cam), {}, 0.0};
        renderer::Image& img = images[size_t(f % 2)];
        std::vector<double> later; // the renders after the first (--repeat), into the same image
        for (int k = 0; k < cli.repeat; ++k) {
            renderer::render(scene, r.camera, cli.render, img, &r.stats);
            if (k == 0) r.firstSeconds = r.stats.seconds;
            else later.push_back(r.stats.seconds);
        }
        if (!later.empty()) { // the median (the lower middle one of an even count)
            std::sort(later.begin(), later.end());
            r.stats.seconds = later[(later.size() - 1) / 2];
        }
        finishWrite(); // the previous frame's
        auto exr = exrOptionsFor(cli, cli.render, tf, st, cam, r.camera);
        const std::string preview = cli.preview.empty() ? "" : cli.turntable ? frameName(cli.preview, f) : cli.preview;
        writing = std::async(std::launch::async, [&img, &encoder, out = r.out, exr = std::move(exr), preview,
                                                  background = cli.background] {
            Timer wt;
            encoder.writeExr(out, img, exr);
            if (!preview.empty()) encoder.writePng(preview, img, background);
            return wt.seconds();
        });
        written = std::move(r);
    }
    finishWrite();
    exitDone(); // every output written: no teardown
}

int run(int argc, char** argv)
{
    return run(parse(argc, argv));
}

int run(const Cli& cli, const distributed::World& world)
{
    if (!cli.help.empty() && world.rank() != 0) return 0; // (the help once)
    if (!cli.help.empty() || !world.distributed()) return run(cli);
    openvdb::initialize();
    const ThreadLimit threads(cli.threads);
    return runDistributed(cli, world);
}

int run(int argc, char** argv, const distributed::World& world)
{
    // (every rank parses alike: a usage error stops each one before any collective)
    return run(parse(argc, argv), world);
}
} // namespace exshade::tools::render
