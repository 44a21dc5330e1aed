// exshade/grids/scenes_tool.h — exshade-scenes as a library: its option table, the parsed
// command line, parse() and the run of the tool, which writes one analytic scene (grids/scenes.h).
// Contract: commandLine() is the one option table (it parses and prints --help); parse() throws
// nothing but exshade errors (UsageError for bad usage). run() prints the help when it was asked
// for, else writes the scene; it returns 0 and throws what the library throws. The tool's main()
// is run() under runTool, which maps those errors to the exit status.
#pragma once
#include "common/cli.h"
#include <array>
#include <string>

namespace exshade::tools::scenes {

/// The command line, parsed.
struct Cli {
    std::string name, out, format = "vdb";
    std::array<int, 3> size{64, 64, 64};
    double noise = 0.0;
    std::string help; ///< the --help text, when it was asked for
};

/// The option table: each option once, with its help and default; it parses the command line into
/// `c` and prints --help.
cli::CommandLine commandLine(Cli& c);
/// The command line (argv[0] the tool), parsed and checked; `help` is set instead when -h/--help
/// was given.
Cli parse(int argc, char** argv);

/// The tool on a parsed command line (see the contract above).
int run(const Cli& c);
/// run(parse(argc, argv)).
int run(int argc, char** argv);

} // namespace exshade::tools::scenes
