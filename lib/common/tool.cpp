#include "common/tool.h"
#include "common/error.h"
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace exshade {

int runTool(const char* name, const std::function<int()>& body, bool report)
{
    try {
        return body();
    } catch (const UsageError& e) {
        if (report) std::fprintf(stderr, "%s: error: %s\n", name, e.what());
        return 2;
    } catch (const std::exception& e) {
        if (report) std::fprintf(stderr, "%s: error: %s\n", name, e.what());
        return 1;
    }
}

void exitDone()
{
    std::fflush(stdout);
    std::fflush(stderr);
    std::_Exit(0);
}

void requireDirectoryFor(const std::string& path)
{
    const auto slash = path.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash + 1);
    struct stat st;
    if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
        throw FileError(path, "cannot write: directory '" + dir + "' does not exist");
}

ThreadLimit::ThreadLimit(int threads)
{
    if (threads > 0)
        mControl = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
}

ThreadLimit::~ThreadLimit() = default;

} // namespace exshade
