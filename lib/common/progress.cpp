#include "common/progress.h"
#include <cstdio>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace exshade {

Progress::Progress(std::string label, uint64_t total, bool enabled)
    : mLabel(std::move(label)), mTotal(total ? total : 1), mEnabled(enabled),
      mStart(std::chrono::steady_clock::now())
{
    // a bar is for a person watching: only on a terminal
    if (!::isatty(2)) mEnabled = false;
}

Progress::~Progress() { finish(); }

void Progress::add(uint64_t n)
{
    const uint64_t done = mDone.fetch_add(n) + n;
    (void)done;
    if (!mEnabled) return;
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                        std::chrono::steady_clock::now() - mStart).count();
    if (ms < 1000) return;
    int64_t last = mLastDrawMs.load();
    if (last >= 0 && ms - last < 200) return;
    if (!mLastDrawMs.compare_exchange_strong(last, ms)) return;
    draw(false);
}

void Progress::draw(bool final)
{
    std::lock_guard<std::mutex> lock(mMutex);
    if (mFinished) return;
    const double frac = final ? 1.0 : std::min(1.0, double(mDone.load()) / double(mTotal));
    const int width = 30, fill = int(frac * width + 0.5);
    std::string bar(fill, '#');
    bar += std::string(width - fill, '.');
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
    std::fprintf(stderr, "\r%-18s [%s] %3d%% %6.1f s", mLabel.c_str(), bar.c_str(), int(frac * 100 + 0.5), s);
    std::fflush(stderr);
    mDrawn = true;
}

void Progress::finish()
{
    if (!mEnabled || mFinished) return;
    if (mDrawn) {
        draw(true);
        std::fprintf(stderr, "\n");
    }
    std::lock_guard<std::mutex> lock(mMutex);
    mFinished = true;
}

uint64_t peakMemoryBytes()
{
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("VmHWM:", 0) == 0) {
            std::istringstream is(line.substr(6));
            uint64_t kb = 0;
            is >> kb;
            return kb * 1024;
        }
    }
    return 0;
}

std::string formatBytes(double bytes)
{
    const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
    int u = 0;
    while (bytes >= 1024.0 && u < 4) { bytes /= 1024.0; ++u; }
    char buf[64];
    std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", bytes, units[u]);
    return buf;
}

} // namespace exshade
