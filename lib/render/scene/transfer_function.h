// exshade/render/scene/transfer_function.h — colour and opacity over data values.
// Contract: piecewise linear between sorted control points, clamped to the end points outside
// them. Opacity is per reference length (one voxel of the smallest spacing); the renderer corrects
// it for its step. Presets are defined relative to the stack's recorded value statistics where
// the data's units are arbitrary (MRI), and in Hounsfield units for CT. Files: exshade's own JSON
// ({"space": "value"|"normalized", "points": [[x, r, g, b, a], ...]}) or ParaView's exported
// colour-map JSON ([{"RGBPoints": [x, r, g, b, ...], "Points": [x, a, mid, sharp, ...]?}]).
// Throws FileError (file) or UsageError (preset name) naming the problem.
#pragma once
#include "common/inline.h"
#include <algorithm>
#include <array>
#include <cstring>
#include <string>
#include <vector>

namespace exshade::render {

struct ControlPoint {
    double x;
    float r, g, b, a;
};

/// The data statistics that relative ("normalized") transfer functions map onto:
/// normalized 0 is `lo` (the stack's visibility threshold), 1 is `hi` (the visible 99th percentile).
struct ValueFrame {
    double lo = 0.0, hi = 1.0;
    double min = 0.0, max = 1.0;
    /// From a stack's metadata: lo the threshold, hi the visible p99 (the maximum if p99 <= lo).
    static ValueFrame of(double thresholdLo, double p99, double valueMin, double valueMax);
};

class TransferFunction {
public:
    /// The largest |value| a control point may have (the table the renderer bakes is float).
    static constexpr double kMaxValue = 1e30;

    TransferFunction() = default;
    explicit TransferFunction(std::vector<ControlPoint> points, std::string name = "custom");

    /// ct-bone, ct-soft, mri-brain, fog, or auto (CT presets when the data reach below -500).
    static TransferFunction preset(const std::string& name, const ValueFrame& frame);
    static TransferFunction fromFile(const std::string& path, const ValueFrame& frame);
    /// A preset by name, or else a file: what --tf takes.
    static TransferFunction fromArgument(const std::string& presetOrPath, const ValueFrame& frame);
    static std::vector<std::string> presetNames();

    const std::vector<ControlPoint>& points() const { return mPoints; }
    const std::string& name() const { return mName; }
    /// Evaluates colour and opacity at v (exact, no table).
    std::array<float, 4> evaluate(double v) const;
    /// The smallest and largest value at which the opacity is > 0 (empty range when none).
    double firstVisible() const;
    double lastVisible() const;
    /// True if the opacity is > 0 anywhere in [a, b] (exact for the piecewise linear function).
    bool anyVisible(double a, double b) const;

private:
    std::vector<ControlPoint> mPoints;
    std::string mName;
};

/// A baked table over [lo, hi] for the hot loop: colour and step-corrected opacity.
struct TransferTable {
    float lo = 0, scale = 0;
    int size = 0;
    float last = 0; ///< float(size - 1): the last entry's position
    std::vector<std::array<float, 4>> rgba; ///< size + 1 entries: the last is repeated
    std::vector<int> visiblePrefix; ///< visiblePrefix[i] = entries with alpha > 0 among [0, i)
    /// `stepRatio` = step length / reference length; alpha' = 1 - (1 - alpha)^stepRatio.
    TransferTable(const TransferFunction& tf, double stepRatio, int size = 4096);
    /// True if operator() can return alpha > 0 for some value in [a, b]: the skipping test.
    /// Decided on the table itself, so a skipped span and a marched one shade identically.
    bool anyVisible(float a, float b) const
    {
        if (a > b) std::swap(a, b);
        const float fa = position(a), fb = position(b);
        const int i = int(fa);
        const int j = std::min(size - 1, fb > float(int(fb)) ? int(fb) + 1 : int(fb));
        return visiblePrefix[j + 1] - visiblePrefix[i] > 0;
    }
    EXSHADE_ALWAYS_INLINE float position(float v) const
    {
        const float f = (v - lo) * scale;
        // max(0, f) first, so that a NaN lands on entry 0, never on an out-of-range index. GCC
        // makes the max a predicted branch; SSE's maxss instead measured 1.04x slower (the
        // table's loads then wait for its result)
        return std::min(std::max(0.0f, f), last);
    }
    /// Colour and opacity at v, linear between entries. rgba holds a copy of the last entry past
    /// the end, so the upper neighbour needs no bound check; the four channels blend as one vector
    /// (the same IEEE operations per channel as four scalar blends).
    EXSHADE_ALWAYS_INLINE std::array<float, 4> operator()(float v) const // per sample: inlined into the loop
    {
        using Float4 = float __attribute__((vector_size(16)));
        const float f = position(v);
        const int i = int(f);
        const float t = f - float(i);
        Float4 a, b;
        std::memcpy(&a, rgba[size_t(i)].data(), sizeof a);
        std::memcpy(&b, rgba[size_t(i) + 1].data(), sizeof b);
        const Float4 r = a + t * (b - a);
        std::array<float, 4> out;
        std::memcpy(out.data(), &r, sizeof r);
        return out;
    }
};

} // namespace exshade::render
