// exshade/tools/exshade-inspect/inspect_tool.h — exshade-inspect as a library: its option table,
// the parsed command line, parse() and the run of the tool.
// Contract: commandLine() is the one option table (it parses and prints --help); parse() checks
// every option and the cross-option rules before any file is read, and throws nothing but exshade
// errors (UsageError for bad usage). run() does what the tool does and returns its exit status: 0
// when every file was read (and, with --check, passed), 1 otherwise; a bad file gets one error line
// on stderr and the rest are still inspected; --slice throws what the library throws. The tool's
// main() is run() under runTool, which maps those errors to the exit status.
#pragma once
#include "common/cli.h"
#include <string>
#include <vector>

namespace exshade::tools::inspect {

/// The command line, parsed.
struct Cli {
    std::vector<std::string> files;
    bool check = false, asJson = false, histogram = true;
    std::string help; ///< the --help text, when it was asked for
    double tolerance = 1e-3;
    std::string slice, output;
};

/// The option table: each option once, with its help and default; it parses the command line into
/// `c` and prints --help.
cli::CommandLine commandLine(Cli& c);
/// The command line (argv[0] the tool), parsed and checked; `help` is set instead when -h/--help
/// was given.
Cli parse(int argc, char** argv);

/// The tool on a parsed command line (see the contract above).
int run(const Cli& cli);
/// run(parse(argc, argv)).
int run(int argc, char** argv);

} // namespace exshade::tools::inspect
