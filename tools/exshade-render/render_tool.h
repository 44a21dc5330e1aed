// exshade/tools/exshade-render/render_tool.h — exshade-render as a library: its option table, the
// parsed command line, parse() and the run of the tool.
// Contract: commandLine() is the one option table (it parses and prints --help); parse() checks
// every option and the cross-option rules before any file is read, and throws nothing but exshade
// errors (UsageError for bad usage). run() does what the tool does: prints the help when it was
// asked for and returns 0, else loads, renders and writes every frame and ends the process through
// exitDone() (lib/common/tool.h) once every output is written; it throws what the library throws.
// The tool's main() is run() under runTool, which maps those errors to the exit status.
#pragma once
#include "common/cli.h"
#include "distributed/world.h"
#include "image/image_io.h"
#include "render/renderer.h"
#include "shading/shading.h"
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace exshade::tools::render {

/// The command line, parsed: the library's option structs as the options set them.
struct Cli {
    std::string input, output, preview, tf = "auto", grid;
    exshade::render::CameraOptions camera;
    exshade::render::RenderOptions render;
    shading::WeightScheme weightScheme = shading::kDefaultWeightScheme;
    std::optional<std::vector<double>> weights;
    std::optional<int> levels;
    // middle grey: exaggerated shading lights a shape's rims fully, and over white they would
    // vanish (the shape would look smaller than its lit picture); black would hide dark shading
    std::array<float, 3> background{0.18f, 0.18f, 0.18f};
    image::ExrOptions exr;
    int threads = 0, turntable = 0, repeat = 1;
    std::optional<double> focusRadius;
    bool verbose = false, quiet = false, elevationGiven = false;
    std::string help; ///< the --help text, when it was asked for
    std::string commandLine;
};

/// The option table: each option once, with its section, help and default (the default-
/// constructed options'); it parses the command line into `c` and prints --help.
cli::CommandLine commandLine(Cli& c);
/// The command line (argv[0] the tool), parsed and checked; `help` is set instead when -h/--help
/// was given.
Cli parse(int argc, char** argv);
/// OUT.exr's name for turntable frame `i`: OUT_0000.exr, ...
std::string frameName(const std::string& path, int i);

/// The render options of a frame of `st`: the command line's, with the levels in use, the
/// scale-term weights (given, or by the weight scheme over the stack's sigmas) and the focus
/// radius resolved and every rule checked (UsageError naming the option).
exshade::render::RenderOptions renderOptionsFor(const Cli& cli, const stack::Stack& st);
/// The --tf transfer function, over the stack's value range.
exshade::render::TransferFunction transferFunctionFor(const Cli& cli, const stack::Stack& st);
/// What -o writes for a frame: the command line's EXR choices and the frame's attributes.
image::ExrOptions exrOptionsFor(const Cli& cli, const exshade::render::RenderOptions& options,
                                const exshade::render::TransferFunction& tf, const stack::Stack& st,
                                const exshade::render::CameraOptions& cam, const exshade::render::Camera& camera);

/// UsageError naming --res when a frame of `camera`'s size would not fit the memory limit.
void checkImageMemory(const exshade::render::CameraOptions& camera);
/// The tool on a parsed command line (see the contract above).
int run(const Cli& cli);
/// run(parse(argc, argv)).
int run(int argc, char** argv);
/// Under mpirun (world.distributed()): the input, a partitioned stack, rendered over the ranks
/// (distributed/render.h); rank 0 writes and prints, and every rank returns 0 (so MPI finalizes)
/// or throws the same error. Otherwise run(cli).
int run(const Cli& cli, const distributed::World& world);
/// run(parse(argc, argv), world).
int run(int argc, char** argv, const distributed::World& world);
/// The render over the ranks (render_ranks.cpp).
int runDistributed(const Cli& cli, const distributed::World& world);

} // namespace exshade::tools::render
