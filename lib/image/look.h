// exshade/image/look.h — image statistics that say how well a rendering shows form and detail
// (docs/LOOK.md). All are measured on what a viewer sees: the image composited over its
// background, sRGB-encoded, as luma Y' = 0.2126 R' + 0.7152 G' + 0.0722 B', over the covered
// pixels only (alpha >= 0.5). Blurs are Gaussian, truncated at 3 sigma, and normalized over the
// covered pixels (blur(Y' m) / blur(m)), so the background never leaks into the statistics.
//   form   = 95th minus 5th percentile of Y' blurred at 12 px: the large-scale light and dark
//            that tell the overall shape;
//   detail = RMS of Y' minus its blur at 3 px: the fine structure;
//   grain  = RMS of Y' minus its blur at 0.7 px: pixel-scale noise (part of detail);
//   spread = 10th percentile of the local detail, sqrt(blur_12((Y' - blur_3 Y')^2)): detail
//            shown *everywhere*, also where a light-facing or turned-away surface saturates (the
//            failure of toon shading that exaggerated shading exists to avoid);
//   washout = the share of the covered pixels where Y' blurred at 3 px is within 0.02 of its
//            white point (its 99th percentile): surfaces turned flat at the image's brightest,
//            whose shape no gradation shows. Relative to the image's own white point: a flat
//            image of any brightness scores 1, and so would a fine pattern so regular that its
//            3 px blur is uniform; a rendering with shadows and varied detail has neither.
// Thread-safe; pure.
#pragma once
#include "image/image.h"
#include <array>

namespace exshade::image {

struct LookStats {
    double form = 0, detail = 0, grain = 0, spread = 0, washout = 0;
    double coverage = 0; ///< covered fraction of the image
};

LookStats lookStats(const Image& img, const std::array<float, 3>& background = {1.0f, 1.0f, 1.0f});

/// The display luma of every pixel (composited, sRGB-encoded) and the coverage mask.
void displayLuma(const Image& img, const std::array<float, 3>& background, std::vector<float>& luma,
                 std::vector<float>& mask);
/// Mask-normalized Gaussian blur of `v` (W x H) at `sigma` pixels.
std::vector<float> maskedBlur(const std::vector<float>& v, const std::vector<float>& mask, int W, int H, double sigma);

} // namespace exshade::image
