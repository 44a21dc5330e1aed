// exshade/image/image_io.h — writing and reading the renderer's images (OpenEXR and libpng).
// Contract: EXR is linear, premultiplied RGBA (half by default, float on request), with optional
// layers "Z" (depth) and "N.X N.Y N.Z" (normal), and string attributes (the parameters and the
// command line) in the header under "exshade:"; the PNG preview is sRGB, composited over a
// background colour. Both go to a temporary file beside the target and are renamed: a failure
// leaves no partial file. Throws FileError naming the file.
#pragma once
#include "image/image.h"
#include <cstdint>
#include <openvdb/openvdb.h>
#include <array>
#include <map>
#include <string>
#include <vector>

namespace exshade::image {

struct ExrOptions {
    bool floatPixels = false;  ///< float instead of half
    bool depth = false;        ///< add the Z layer
    bool normal = false;       ///< add the N.X, N.Y, N.Z layer
    std::map<std::string, std::string> attributes; ///< written as "exshade:KEY"
};

void writeExr(const std::string& path, const Image& img, const ExrOptions& o);
void writePng(const std::string& path, const Image& img, const std::array<float, 3>& background);
/// The bytes writeExr and writePng write (`path` names the target in an error: FileError).
std::string encodeExr(const Image& img, const ExrOptions& o, const std::string& path);
std::string encodePng(const Image& img, const std::array<float, 3>& background, const std::string& path);

/// Encodes and writes frames, keeping its memory (the channel planes, the 8-bit pixels, the
/// file's bytes) from one call to the next: a sequence of frames (a turntable, a viewer) writes
/// each without allocating those buffers again or faulting in fresh pages for them (libpng's,
/// zlib's and OpenEXR's own state is still made per frame). One thread at a time; the bytes
/// returned stay valid until the next call.
class ImageEncoder {
public:
    const std::string& exr(const Image& img, const ExrOptions& o, const std::string& path);
    const std::string& png(const Image& img, const std::array<float, 3>& background, const std::string& path);
    void writeExr(const std::string& path, const Image& img, const ExrOptions& o);
    void writePng(const std::string& path, const Image& img, const std::array<float, 3>& background);

private:
    std::vector<float> mFloats;
    std::vector<uint16_t> mHalves; ///< half bits
    std::vector<uint8_t> mRgb8;
    std::string mBytes;
};

/// What readExr returns: channel names, size, pixels (all channels, float) and attributes.
struct ExrContents {
    int width = 0, height = 0;
    std::vector<std::string> channels;
    std::vector<float> pixels;
    std::map<std::string, std::string> attributes;
    std::string pixelType;
};
ExrContents readExr(const std::string& path);

/// Draws slice `index` across `axis` (0 = x, 1 = y, 2 = z) of a float or Vec3s grid as a PNG
/// (through a temporary file): scalars through a viridis-like colour map over the slice's value
/// range, vectors as RGB = 0.5 + 0.5 v. The first remaining axis runs right, the second up.
/// Throws FileError for an unsupported grid type or an index outside the grid's bounds.
void writeSlice(const std::string& path, const openvdb::GridBase& grid, int axis, int index);

/// Linear to sRGB for one channel in [0, 1].
float linearToSrgb(float x);
/// lround(linearToSrgb(x) * 255), the 8-bit code, without a pow per call (a search in the 255
/// code thresholds, each found once by bisection on that expression; the same code for every
/// float, which tests check around every threshold).
uint8_t linearToSrgb8(float x);

} // namespace exshade::image
