// exshade/tools/exshade-prep/prep_tool.h — exshade-prep as a library: its option table, the parsed
// command line, parse() and the run of the tool.
// Contract: commandLine() is the one option table (it parses and prints --help); parse() checks
// every option and the cross-option rules before any file is read, and throws nothing but exshade
// errors (UsageError for bad usage). run() does what the tool does: prints the help when it was
// asked for and returns 0, else imports, prepares and writes the stack, prints its summary (unless
// --quiet) and ends the process through exitDone() (lib/common/tool.h) once the stack is written;
// it throws what the library throws. The tool's main() is run() under runTool, which maps those
// errors to the exit status.
#pragma once
#include "common/cli.h"
#include "distributed/world.h"
#include "stack/prepare.h"
#include <string>

namespace exshade::tools::prep {

/// The command line, parsed: the library's options as the options set them.
struct Cli {
    std::string input, output;
    stack::PrepOptions prep;
    int partSize = 0; ///< > 0: write a partitioned stack, prepared in parts of this many voxels a side
    int parts = 0;    ///< > 0: a partitioned stack of this many k-d parts (under mpirun: 0 is one a rank)
    bool merge = false; ///< the input, a partitioned stack, joined into one stack file
    bool verbose = false, quiet = false;
    std::string help; ///< the --help text, when it was asked for
    std::string commandLine;
};

/// The option table: each option once, with its section, help and default (the default-
/// constructed options'); it parses the command line into `c` and prints --help.
cli::CommandLine commandLine(Cli& c);
/// The command line (argv[0] the tool), parsed and checked; `help` is set instead when -h/--help
/// was given.
Cli parse(int argc, char** argv);

/// The tool on a parsed command line (see the contract above); under mpirun (world.distributed())
/// or with --parts, the distributed prep (distributed/prep.h): every rank runs it, rank 0 prints,
/// and it returns 0 instead of ending the process, so that MPI is finalized.
int run(const Cli& cli, const distributed::World& world);
/// run(parse(argc, argv), world).
int run(int argc, char** argv, const distributed::World& world);

} // namespace exshade::tools::prep
