// exshade/common/tool.h — what every exshade tool's main() shares.
// Contract: runTool runs the body and maps exceptions to one "NAME: error: MESSAGE" line on stderr
// and an exit status: UsageError 2, any other exception 1; the body's own return otherwise.
// requireDirectoryFor throws FileError when the directory an output goes to does not exist, so a
// tool fails before doing the work. ThreadLimit caps TBB's worker threads for its lifetime
// (0: all cores).
#pragma once
#include <tbb/global_control.h>
#include <functional>
#include <memory>
#include <string>

namespace exshade {

int runTool(const char* name, const std::function<int()>& body);
/// Called first in main(): re-executes the process once (execv of /proc/self/exe, same argv)
/// with glibc's malloc asked to back its heap with transparent huge pages
/// (GLIBC_TUNABLES=glibc.malloc.hugetlb=1, with freed memory kept rather than trimmed and each
/// heap grown 64 MB at a time: appended to any tunables already set), when the
/// kernel gives them on request only ("madvise" mode) and the variable does not set hugetlb
/// already. A tool that allocates hundreds of MB of small tree nodes spends most of its load
/// and scene build in page faults otherwise (docs/BENCHMARKS.md). Returns normally when it does
/// not apply or the exec fails; EXSHADE_HUGE_PAGES=0 turns it off. The re-executed process
/// carries EXSHADE_REEXECUTED=1, so it never re-executes again; secure (setuid) processes and
/// runs under valgrind are left alone.
void preferHugePages(char** argv);
void requireDirectoryFor(const std::string& outputPath);
/// Ends a tool whose every output is written and closed: flushes stdout and stderr and leaves
/// with status 0 without running destructors, so the hundreds of MB of tree nodes a run holds
/// are returned to the system at once rather than freed node by node (docs/BENCHMARKS.md).
[[noreturn]] void exitDone();

class ThreadLimit {
public:
    explicit ThreadLimit(int threads);
    ~ThreadLimit();
private:
    std::unique_ptr<tbb::global_control> mControl;
};

} // namespace exshade
