// exshade/common/progress.h — a progress bar on stderr, timers and peak memory.
// Contract: Progress is thread-safe (add() from any thread); it draws only when stderr is a
// terminal-or-not and the work has run for over a second, and never when quiet.
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace exshade {

class Progress {
public:
    Progress(std::string label, uint64_t total, bool enabled);
    ~Progress();
    void add(uint64_t n);
    void finish();
private:
    void draw(bool final);
    std::string mLabel;
    uint64_t mTotal;
    bool mEnabled;
    std::atomic<uint64_t> mDone{0};
    std::chrono::steady_clock::time_point mStart;
    std::atomic<int64_t> mLastDrawMs{-1};
    std::mutex mMutex;
    bool mDrawn = false, mFinished = false;
};

/// Seconds since construction.
class Timer {
public:
    Timer() : mStart(std::chrono::steady_clock::now()) {}
    double seconds() const
    {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
    }
    void reset() { mStart = std::chrono::steady_clock::now(); }
private:
    std::chrono::steady_clock::time_point mStart;
};

/// Peak resident set size of this process, in bytes (VmHWM).
uint64_t peakMemoryBytes();
/// "12.3 MiB"
std::string formatBytes(double bytes);

} // namespace exshade
