// exshade/tools/exshade-view/request.h — a viewer request's query, read as exshade-render's
// command line.
// Contract: every NAME=VALUE of the query but the viewer's own (token, stack, format, stream, x,
// y) is exshade-render's option --NAME: a flag takes 1 (on) or 0 (off), any other option its
// value. They are appended, in the order of their names (the server's query map sorts them; a
// repeated name: the last wins, as on the command line), to "exshade-render STACK -o view.exr --preview view.png" and parsed by exshade-render's own parser (tools/exshade-render/render_tool.h), so a
// bad value is the command line's UsageError, and the arguments are the command line that
// reproduces the request's image. Options that name files or processes (forbiddenOptions()) and a
// --tf that is not a preset (it would be a file) are UsageErrors, as is an image of more than
// `maxPixels` pixels. Throws nothing but exshade errors.
#pragma once
#include "tools/exshade-render/render_tool.h"
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace exshade::tools::view {

/// A query's NAME=VALUE pairs (decoded), in order.
using Params = std::vector<std::pair<std::string, std::string>>;

/// exshade-render's options (long names, without the dashes) that a request may not give.
const std::vector<std::string>& forbiddenOptions();

struct Request {
    size_t stack = 0;                       ///< stack=I: the stack's index
    bool exr = false;                       ///< format=exr (else png)
    std::string stream;                     ///< stream=ID: a newer request of it replaces this one
    std::optional<std::array<double, 2>> at; ///< x=PX&y=PY: an image position (pick)
    tools::render::Cli cli;                 ///< the options, as exshade-render parses them
    std::vector<std::string> args;          ///< that command line, argv[0] "exshade-render"
};

/// The request `params` make for the stacks at `stackPaths` (UsageError on any bad part).
Request parseRequest(const Params& params, const std::vector<std::string>& stackPaths, int64_t maxPixels);

/// `args` as one line a POSIX shell reads back into them (single quotes where needed).
std::string shellCommand(const std::vector<std::string>& args);

} // namespace exshade::tools::view
