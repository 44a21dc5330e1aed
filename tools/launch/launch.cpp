// exshade/tools/launch/launch.cpp — bin/exshade-render and bin/exshade-prep: each sets glibc's
// malloc tunables, which glibc reads only when a process starts, then runs its tool
// (libexec/exshade/NAME, beside bin/) in its place (execv, the same argv and environment).
//
// The tunables back the heap with transparent huge pages (glibc.malloc.hugetlb=1, glibc 2.35+),
// keep freed memory rather than trim it (trim_threshold, mmap_threshold) and grow each heap
// 64 MB at a time (top_pad). A tool that allocates hundreds of MB of small tree nodes spends most
// of its load and scene build in page faults and heap-growing system calls without them
// (docs/BENCHMARKS.md, "One image, the whole process"). They are appended to any GLIBC_TUNABLES
// already set, and left out when: EXSHADE_HUGE_PAGES=0; the variable sets hugetlb already (the
// user's own choice); the kernel is not in its "madvise" mode, the only one in which hugetlb
// changes anything ("always" backs every heap with huge pages already, "never" backs none); the
// process is secure (setuid: glibc drops the tunables).
// This launcher links no library but libc, so its start costs a millisecond, where a tool that
// re-executed itself paid twice for loading OpenVDB (about 70 ms each, nearly all its relocations).
// To profile a tool (valgrind, perf), run libexec/exshade/NAME directly, with the tunables set.
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sys/auxv.h>
#include <unistd.h>

#ifndef EXSHADE_TOOL
#error "EXSHADE_TOOL (the tool's name) must be defined"
#endif

namespace {

constexpr const char* kTunables = "glibc.malloc.hugetlb=1:glibc.malloc.trim_threshold=4294967295"
                                  ":glibc.malloc.mmap_threshold=33554432:glibc.malloc.top_pad=67108864";

bool hugePagesOnRequest()
{
    std::FILE* f = std::fopen("/sys/kernel/mm/transparent_hugepage/enabled", "r");
    if (!f) return false;
    char line[256] = {};
    const bool ok = std::fgets(line, sizeof line, f) != nullptr;
    std::fclose(f);
    return ok && std::strstr(line, "[madvise]") != nullptr;
}

void setTunables()
{
    const char* off = std::getenv("EXSHADE_HUGE_PAGES");
    if (off && std::strcmp(off, "0") == 0) return;
    if (::getauxval(AT_SECURE)) return;
    const char* current = std::getenv("GLIBC_TUNABLES");
    if (current && std::strstr(current, "glibc.malloc.hugetlb")) return;
    if (!hugePagesOnRequest()) return;
    static char value[8192];
    const int n = current && *current ? std::snprintf(value, sizeof value, "%s:%s", current, kTunables)
                                      : std::snprintf(value, sizeof value, "%s", kTunables);
    if (n > 0 && size_t(n) < sizeof value) ::setenv("GLIBC_TUNABLES", value, 1);
}

} // namespace

int main(int, char** argv)
{
    // the tool lies at ../libexec/exshade/NAME from this program's own directory: /proc/self/exe,
    // or, without /proc (a chroot, a sandbox), the path this program was started by when it has one
    static char path[PATH_MAX + 64];
    const ssize_t n = ::readlink("/proc/self/exe", path, PATH_MAX);
    if (n > 0 && n < PATH_MAX) {
        path[n] = '\0';
    } else if (argv[0] && std::strchr(argv[0], '/') && std::strlen(argv[0]) < PATH_MAX) {
        std::strcpy(path, argv[0]);
    } else {
        std::fprintf(stderr, "%s: error: cannot find this program's directory (/proc/self/exe: %s)\n", EXSHADE_TOOL,
                     n < 0 ? std::strerror(errno) : "path too long");
        return 127;
    }
    char* slash = std::strrchr(path, '/');
    if (!slash) {
        std::fprintf(stderr, "%s: error: cannot find this program's directory (/proc/self/exe is %s)\n", EXSHADE_TOOL, path);
        return 127;
    }
    std::snprintf(slash + 1, sizeof path - size_t(slash + 1 - path), "../libexec/exshade/%s", EXSHADE_TOOL);
    setTunables();
    ::execv(path, argv);
    std::fprintf(stderr, "%s: error: cannot run %s: %s\n", EXSHADE_TOOL, path, std::strerror(errno));
    return 127;
}
