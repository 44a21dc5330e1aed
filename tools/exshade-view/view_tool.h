// exshade/tools/exshade-view/view_tool.h — exshade-view as a library: its option table, the
// parsed command line and the run of the tool.
// Contract: parse() checks every option before any file is read (UsageError for bad usage).
// run() loads the stacks, binds, prints the URL to open as one line on stdout, and serves until
// SIGINT or SIGTERM, then returns 0.
#pragma once
#include "common/cli.h"
#include <string>
#include <vector>

namespace exshade::tools::view {

struct Cli {
    std::vector<std::string> stacks;
    std::string host = "127.0.0.1";
    int port = 8470;
    std::vector<std::string> allowHosts;
    std::string token;
    int threads = 0;
    long long maxPixels = 2048LL * 2048;
    std::string help; ///< the --help text, when it was asked for
};

cli::CommandLine commandLine(Cli& c);
Cli parse(int argc, char** argv);
int run(const Cli& cli);
int run(int argc, char** argv);

} // namespace exshade::tools::view
