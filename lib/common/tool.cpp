#include "common/tool.h"
#include "common/error.h"
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <sys/auxv.h>
#include <sys/stat.h>
#include <unistd.h>

namespace exshade {

int runTool(const char* name, const std::function<int()>& body)
{
    try {
        return body();
    } catch (const UsageError& e) {
        std::fprintf(stderr, "%s: error: %s\n", name, e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: error: %s\n", name, e.what());
        return 1;
    }
}

void preferHugePages(char** argv)
{
    const char* off = std::getenv("EXSHADE_HUGE_PAGES");
    if (off && std::strcmp(off, "0") == 0) return;
    if (std::getenv("EXSHADE_REEXECUTED")) return; // once: our own mark, whatever glibc keeps of the tunables
    if (::getauxval(AT_SECURE)) return;              // glibc drops malloc tunables for secure processes
    const char* preload = std::getenv("LD_PRELOAD");
    if (preload && std::strstr(preload, "vgpreload")) return; // under valgrind /proc/self/exe is valgrind
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    const std::string current = tunables ? tunables : "";
    if (current.find("glibc.malloc.hugetlb") != std::string::npos) return; // the user's own choice
    {
        std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
        std::string line;
        if (!std::getline(mode, line) || line.find("[madvise]") == std::string::npos) return;
    } // closed before the exec
    // and keep freed memory (scratch buffers of the reads) for reuse rather than trim it and
    // fault it in again, 2 MB at a time; grow each heap 64 MB at a time (top_pad), not by the
    // request, so that hundreds of MB of small tree nodes take a few brk and mprotect calls, not
    // thousands, and come in whole huge pages (docs/BENCHMARKS.md: the load 0.19 -> 0.14 s)
    const std::string ours = "glibc.malloc.hugetlb=1:glibc.malloc.trim_threshold=4294967295:glibc.malloc.mmap_threshold=33554432"
                             ":glibc.malloc.top_pad=67108864";
    const std::string value = current.empty() ? ours : current + ":" + ours;
    if (::setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0 || ::setenv("EXSHADE_REEXECUTED", "1", 1) != 0) return;
    ::execv("/proc/self/exe", argv);
    // the exec failed (no /proc, say): run on as we are, with the environment as it was
    if (tunables) ::setenv("GLIBC_TUNABLES", current.c_str(), 1);
    else ::unsetenv("GLIBC_TUNABLES");
    ::unsetenv("EXSHADE_REEXECUTED");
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
