#include "image/difference.h"
#include "common/error.h"
#include <algorithm>
#include <cmath>
#include <vector>

namespace exshade::image {

Difference difference(const Image& a, const Image& b)
{
    if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size())
        throw Error("image difference: the images differ in size");
    Difference d;
    std::vector<double> largest;
    double sum = 0.0;
    for (size_t i = 0, n = a.rgba.size() / 4; i < n; ++i) {
        if (!(a.rgba[i * 4 + 3] > 1.0f / 255.0f || b.rgba[i * 4 + 3] > 1.0f / 255.0f)) continue;
        double m = 0.0;
        for (int c = 0; c < 4; ++c) {
            const double e = double(a.rgba[i * 4 + c]) - double(b.rgba[i * 4 + c]);
            sum += e * e;
            m = std::max(m, std::fabs(e));
        }
        largest.push_back(m);
    }
    d.covered = largest.size();
    if (largest.empty()) return d;
    d.rms = std::sqrt(sum / (4.0 * double(largest.size())));
    std::sort(largest.begin(), largest.end());
    d.p999 = largest[std::min(largest.size() - 1, size_t(std::ceil(0.999 * double(largest.size()))) - 1)];
    d.max = largest.back();
    return d;
}

} // namespace exshade::image
