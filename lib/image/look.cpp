#include "image/look.h"
#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>

namespace exshade::image {

namespace {

float srgb(float x)
{
    x = std::clamp(x, 0.0f, 1.0f);
    return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

/// One separable pass of a truncated Gaussian along x (dx = 1) or y.
std::vector<float> pass(const std::vector<float>& v, int W, int H, const std::vector<float>& k, bool alongX)
{
    const int R = int(k.size()) / 2;
    std::vector<float> out(v.size(), 0.0f);
    tbb::parallel_for(0, H, [&](int y) {
        for (int x = 0; x < W; ++x) {
            float s = 0.0f;
            for (int d = -R; d <= R; ++d) {
                const int xx = alongX ? x + d : x, yy = alongX ? y : y + d;
                if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
                s += k[size_t(d + R)] * v[size_t(yy) * W + xx];
            }
            out[size_t(y) * W + x] = s;
        }
    });
    return out;
}

double rms(const std::vector<float>& a, const std::vector<float>& b, const std::vector<float>& m)
{
    double s = 0, n = 0;
    for (size_t i = 0; i < a.size(); ++i)
        if (m[i] > 0.0f) {
            s += double(a[i] - b[i]) * double(a[i] - b[i]);
            n += 1;
        }
    return n > 0 ? std::sqrt(s / n) : 0.0;
}

} // namespace

void displayLuma(const Image& img, const std::array<float, 3>& bg, std::vector<float>& luma, std::vector<float>& mask)
{
    const size_t n = size_t(img.width) * img.height;
    luma.assign(n, 0.0f);
    mask.assign(n, 0.0f);
    for (size_t i = 0; i < n; ++i) {
        const float* p = img.rgba.data() + 4 * i;
        const float a = p[3];
        float c[3];
        for (int ch = 0; ch < 3; ++ch) c[ch] = srgb(p[ch] + (1.0f - a) * bg[size_t(ch)]);
        luma[i] = 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2];
        mask[i] = a >= 0.5f ? 1.0f : 0.0f;
    }
}

std::vector<float> maskedBlur(const std::vector<float>& v, const std::vector<float>& mask, int W, int H, double sigma)
{
    const int R = std::max(1, int(std::ceil(3.0 * sigma)));
    std::vector<float> k(size_t(2 * R + 1));
    for (int d = -R; d <= R; ++d) k[size_t(d + R)] = float(std::exp(-0.5 * d * d / (sigma * sigma)));
    std::vector<float> vm(v.size());
    for (size_t i = 0; i < v.size(); ++i) vm[i] = v[i] * mask[i];
    const auto num = pass(pass(vm, W, H, k, true), W, H, k, false);
    const auto den = pass(pass(mask, W, H, k, true), W, H, k, false);
    std::vector<float> out(v.size(), 0.0f);
    for (size_t i = 0; i < v.size(); ++i) out[i] = den[i] > 1e-6f ? num[i] / den[i] : 0.0f;
    return out;
}

LookStats lookStats(const Image& img, const std::array<float, 3>& background)
{
    std::vector<float> y, m;
    displayLuma(img, background, y, m);
    const int W = img.width, H = img.height;
    LookStats s;
    std::vector<float> covered;
    const auto b12 = maskedBlur(y, m, W, H, 12.0);
    for (size_t i = 0; i < y.size(); ++i)
        if (m[i] > 0.0f) covered.push_back(b12[i]);
    s.coverage = double(covered.size()) / double(std::max<size_t>(1, y.size()));
    if (covered.empty()) return s;
    std::sort(covered.begin(), covered.end());
    auto pct = [&](double q) { return double(covered[size_t(q * double(covered.size() - 1))]); };
    s.form = pct(0.95) - pct(0.05);
    const auto b3 = maskedBlur(y, m, W, H, 3.0);
    {
        // at 3 px, so that a lone thin white crest (detail) falls below a flat white area's level
        std::vector<float> v;
        for (size_t i = 0; i < y.size(); ++i)
            if (m[i] > 0.0f) v.push_back(b3[i]);
        std::sort(v.begin(), v.end());
        const float white = v[size_t(0.99 * double(v.size() - 1))];
        const auto first = std::lower_bound(v.begin(), v.end(), white - 0.02f);
        s.washout = double(v.end() - first) / double(v.size());
    }
    s.detail = rms(y, b3, m);
    s.grain = rms(y, maskedBlur(y, m, W, H, 0.7), m);
    std::vector<float> hp2(y.size());
    for (size_t i = 0; i < y.size(); ++i) hp2[i] = (y[i] - b3[i]) * (y[i] - b3[i]);
    const auto local = maskedBlur(hp2, m, W, H, 12.0);
    covered.clear();
    for (size_t i = 0; i < y.size(); ++i)
        if (m[i] > 0.0f) covered.push_back(std::sqrt(std::max(0.0f, local[i])));
    std::sort(covered.begin(), covered.end());
    s.spread = pct(0.10);
    return s;
}

} // namespace exshade::image
