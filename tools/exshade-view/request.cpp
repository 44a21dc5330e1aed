#include "tools/exshade-view/request.h"
#include "common/error.h"
#include "common/parse.h"
#include "render/scene/transfer_function.h"
#include <algorithm>
#include <cctype>
#include <map>

namespace exshade::tools::view {

namespace {

const std::vector<std::string> kOwn = {"token", "stack", "format", "stream", "x", "y"};

/// exshade-render's options by long name: whether each is a flag.
const std::map<std::string, bool>& renderOptions()
{
    static const std::map<std::string, bool> table = [] {
        tools::render::Cli c;
        const cli::CommandLine table = tools::render::commandLine(c);
        std::map<std::string, bool> m;
        for (const auto& o : table.options())
            if (o.name.compare(0, 2, "--") == 0) m[o.name.substr(2)] = o.flag();
        return m;
    }();
    return table;
}

bool contains(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

} // namespace

const std::vector<std::string>& forbiddenOptions()
{
    static const std::vector<std::string> names = {"output", "preview", "grid", "turntable", "repeat", "threads",
                                                   "verbose", "quiet", "help", "brick-budget"};
    return names;
}

Request parseRequest(const Params& params, const std::vector<std::string>& stackPaths, int64_t maxPixels)
{
    Request r;
    std::optional<double> x, y;
    std::vector<std::string> options;
    for (const auto& [name, value] : params) {
        if (name == "token") continue;
        if (name == "stack") { r.stack = size_t(parseInt("stack", value, 0, int64_t(stackPaths.size()) - 1)); continue; }
        if (name == "format") {
            if (value != "png" && value != "exr") throw UsageError("format: png|exr, not '" + value + "'");
            r.exr = value == "exr";
            continue;
        }
        if (name == "stream") {
            if (value.size() > 64) throw UsageError("stream: at most 64 characters");
            r.stream = value;
            continue;
        }
        if (name == "x") { x = parseDouble("x", value, -1e6, 1e6); continue; }
        if (name == "y") { y = parseDouble("y", value, -1e6, 1e6); continue; }
        const auto it = renderOptions().find(name);
        if (it == renderOptions().end() || name == "help")
            throw UsageError("unknown option '--" + name + "' (see exshade-render --help)");
        if (contains(forbiddenOptions(), name)) throw UsageError("--" + name + ": not an option of the viewer");
        if (it->second) { // a flag
            if (value == "1") options.push_back("--" + name);
            else if (value != "0") throw UsageError("--" + name + ": a flag takes 1 or 0, not '" + value + "'");
            continue;
        }
        if (name == "tf" && !contains(exshade::render::TransferFunction::presetNames(), value)) {
            std::string presets;
            for (const auto& p : exshade::render::TransferFunction::presetNames()) presets += (presets.empty() ? "" : "|") + p;
            throw UsageError("--tf: the viewer takes a preset (" + presets + "), not '" + value + "'");
        }
        options.push_back("--" + name);
        options.push_back(value);
    }
    if (x.has_value() != y.has_value()) throw UsageError("x and y: a position needs both");
    if (x) r.at = std::array<double, 2>{*x, *y};
    if (stackPaths.empty()) throw UsageError("stack: the viewer holds no stack");
    r.args = {"exshade-render", stackPaths[r.stack], "-o", "view.exr", "--preview", "view.png"};
    r.args.insert(r.args.end(), options.begin(), options.end());
    std::vector<char*> argv;
    for (auto& a : r.args) argv.push_back(a.data());
    r.cli = tools::render::parse(int(argv.size()), argv.data());
    const int64_t pixels = int64_t(r.cli.camera.width) * r.cli.camera.height;
    if (pixels > maxPixels)
        throw UsageError("--res " + std::to_string(r.cli.camera.width) + "," + std::to_string(r.cli.camera.height) + ": " +
                         std::to_string(pixels) + " pixels, more than the viewer's --max-pixels " + std::to_string(maxPixels));
    return r;
}

std::string shellCommand(const std::vector<std::string>& args)
{
    std::string out;
    for (const auto& a : args) {
        const bool plain = !a.empty() && std::all_of(a.begin(), a.end(), [](char c) {
            return std::isalnum(static_cast<unsigned char>(c)) || std::string("-_./,:=+@%").find(c) != std::string::npos;
        });
        std::string q = a;
        if (!plain) {
            q = "'";
            for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
            q += "'";
        }
        out += (out.empty() ? "" : " ") + q;
    }
    return out;
}

} // namespace exshade::tools::view
