// Harness: exshade-view's request parser (parseRequest of the library exshade_view_request,
// tools/exshade-view/request.h) and the shell command it makes. The input is a query string,
// NAME=VALUE pairs separated by '&', percent-decoded as a server decodes them. Only parsing runs:
// no file is read or written.
#include "fuzz_common.h"
#include "tools/exshade-view/request.h"
#include <string>

namespace {

std::string decode(const std::string& s)
{
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '+') out += ' ';
        else if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
                 std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
            out += char(std::stoi(s.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else out += s[i];
    }
    return out;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    exshade::fuzz::init();
    if (size > 4096) return 0;
    const std::string q(reinterpret_cast<const char*>(data), size);
    exshade::tools::view::Params params;
    for (size_t pos = 0; pos <= q.size();) {
        size_t end = q.find('&', pos);
        if (end == std::string::npos) end = q.size();
        const std::string item = q.substr(pos, end - pos);
        const size_t eq = item.find('=');
        params.emplace_back(decode(item.substr(0, eq)), eq == std::string::npos ? "" : decode(item.substr(eq + 1)));
        pos = end + 1;
    }
    if (params.size() > 64) return 0;
    exshade::fuzz::expectOnlyExshadeErrors([&] {
        const auto r = exshade::tools::view::parseRequest(params, {"/data/a.vdb", "/data/b.vdb"}, 1 << 22);
        (void)exshade::tools::view::shellCommand(r.args);
    });
    return 0;
}
