// exshade/common/parse.h — strict parsing of numbers and lists given on the command line.
// Contract: the whole string must be consumed and the value lie in [lo, hi]; otherwise UsageError
// naming the option. No locale dependence.
#pragma once
#include "common/error.h"
#include <array>
#include <string>
#include <vector>

namespace exshade {

double parseDouble(const std::string& option, const std::string& text,
                   double lo = -1e300, double hi = 1e300);
long long parseInt(const std::string& option, const std::string& text,
                   long long lo = -(1LL << 62), long long hi = (1LL << 62));
/// "a,b,c" with exactly n numbers.
std::vector<double> parseDoubleList(const std::string& option, const std::string& text, size_t n,
                                    double lo = -1e300, double hi = 1e300);
std::vector<long long> parseIntList(const std::string& option, const std::string& text, size_t n,
                                    long long lo, long long hi);

/// A minimal declarative command-line reader: "--name value", "--name=value" and flags.
/// Tools list their options once; the same table prints --help with the defaults.
class ArgReader {
public:
    ArgReader(int argc, char** argv);
    /// The next argument, or empty when done. Positional arguments come back as they are.
    bool next(std::string& arg);
    /// The value of the option just read (from "--x=v" or the following argument).
    std::string value(const std::string& option);
    /// True if the current option came with an inline "=value".
private:
    std::vector<std::string> mArgs;
    size_t mPos = 0;
    std::string mInline;
    bool mHasInline = false;
};

} // namespace exshade
