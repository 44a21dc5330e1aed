// exshade/image/difference.h — how far one rendered image is from another, over what they show.
// Contract: over the covered pixels (alpha above 1/255 in either image), the RMS of the
// premultiplied RGBA differences (all four channels) and the 99.9th percentile of each pixel's
// largest absolute channel difference; images of different sizes are an Error. Nothing covered:
// zeros.
#pragma once
#include "image/image.h"
#include <cstddef>

namespace exshade::image {

struct Difference {
    double rms = 0.0, p999 = 0.0, max = 0.0;
    size_t covered = 0;
};

Difference difference(const Image& a, const Image& b);

} // namespace exshade::image
