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

/// `report` false: the status only, no line (a distributed tool's ranks but one).
int runTool(const char* name, const std::function<int()>& body, bool report = true);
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
