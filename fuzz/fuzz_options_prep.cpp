// Harness: exshade-prep's option parser and validation (parse() of the library exshade_prep_tool,
// tools/exshade-prep/prep_tool.h). The input is the argument list, split at NUL bytes; argv[0] is the
// tool's name. Only parsing runs: no file is read or written.
#include "fuzz_common.h"
#include "tools/exshade-prep/prep_tool.h"
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    exshade::fuzz::init();
    std::vector<std::string> args{"exshade-prep"};
    std::string cur;
    for (size_t i = 0; i < size; ++i) {
        if (data[i] == 0) { args.push_back(cur); cur.clear(); }
        else cur += char(data[i]);
    }
    if (!cur.empty()) args.push_back(cur);
    if (args.size() > 64) return 0;
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(&a[0]);
    argv.push_back(nullptr);
    namespace tool = exshade::tools::prep;
    exshade::fuzz::expectOnlyExshadeErrors([&] { (void)tool::parse(int(args.size()), argv.data()); });
    return 0;
}
