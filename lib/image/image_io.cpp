#include "image/image_io.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfThreading.h>
#include <Imath/half.h>
#include <png.h>
#include <tbb/global_control.h>
#include <algorithm>
#include <array>
#include <cstdint>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <fstream>

namespace exshade::image {

// OpenEXR and libpng directly, not OpenImageIO: OpenImageIO links some 260 shared libraries,
// which cost every tool about 0.5 s of start-up before main() (docs/BENCHMARKS.md, latency).

namespace {

/// OpenEXR compresses (and decompresses) blocks of scan lines on its global thread pool: as many
/// threads as TBB may use (the tools' --threads, through tbb::global_control).
void matchExrThreadsToTbb()
{
    static std::mutex m;
    const std::lock_guard<std::mutex> lock(m);
    const int n = int(std::max<size_t>(1, tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
    if (Imf::globalThreadCount() != n) Imf::setGlobalThreadCount(n);
}

/// `bytes` as the file `path`, through a temporary file (a failure to write, flush or close is a
/// FileError naming `path`; `what` names the format in it).
void writeBytes(const std::string& path, const std::string& bytes, const char* what)
{
    exshade::writeAtomically(path, [&](const std::string& tmp) {
        std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
        if (!os) throw FileError(path, std::string("cannot write: ") + std::strerror(errno));
        os.write(bytes.data(), std::streamsize(bytes.size()));
        os.close();
        if (!os) throw FileError(path, std::string("cannot write ") + what + ": the stream failed on write, flush or close (disk full?)");
    });
}

/// An 8-bit RGB PNG in memory. `context` names the target in an error.
std::string encodePngRgb8(int width, int height, const std::vector<uint8_t>& px, const std::string& context)
{
    png_image im;
    std::memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    im.width = png_uint_32(width);
    im.height = png_uint_32(height);
    im.format = PNG_FORMAT_RGB;
    im.flags = PNG_IMAGE_FLAG_FAST; // zlib for speed: the previews are written every frame (a viewer, a turntable)
    const auto fail = [&]() {
        const std::string e = im.message[0] ? im.message : "libpng failed";
        png_image_free(&im);
        throw FileError(context, "cannot write PNG: " + e);
    };
    // one compression into a buffer of the bound libpng gives (asking for the size first would
    // compress twice)
    png_alloc_size_t size = PNG_IMAGE_PNG_SIZE_MAX(im);
    std::string out(size, '\0');
    if (!png_image_write_to_memory(&im, out.data(), &size, 0, px.data(), 0, nullptr)) fail();
    out.resize(size);
    return out;
}

/// An OpenEXR output stream into memory.
class MemoryStream : public Imf::OStream {
public:
    MemoryStream() : Imf::OStream("memory") {}
    void write(const char c[], int n) override
    {
        if (mPos + size_t(n) > mData.size()) mData.resize(mPos + size_t(n));
        std::memcpy(&mData[mPos], c, size_t(n));
        mPos += size_t(n);
    }
    uint64_t tellp() override { return mPos; }
    void seekp(uint64_t pos) override { mPos = size_t(pos); }
    std::string take() { return std::move(mData); }

private:
    std::string mData;
    size_t mPos = 0;
};

/// The EXR channels written, in order: RGBA, Z and N.X/Y/Z when asked for, then the image's term
/// layers (exaggerated shading with RenderOptions::termLayers): albedo, then c_0 .. c_{L-2} as
/// scale0 .., and the base coat as base.
std::vector<std::string> exrChannelNames(const Image& img, const ExrOptions& o)
{
    std::vector<std::string> names{"R", "G", "B", "A"};
    if (o.depth) names.push_back("Z");
    if (o.normal) { names.push_back("N.X"); names.push_back("N.Y"); names.push_back("N.Z"); }
    if (img.termCount > 0) {
        for (const char* ch : {"R", "G", "B"}) names.push_back(std::string("albedo.") + ch);
        for (int j = 0; j < img.termCount; ++j) {
            const std::string layer = j + 1 < img.termCount ? "scale" + std::to_string(j) : "base";
            for (const char* ch : {"R", "G", "B"}) names.push_back(layer + "." + ch);
        }
    }
    return names;
}

/// One plane per channel, in exrChannelNames' order: OpenEXR reads each through its own slice.
std::vector<float> channelPlanes(const Image& img, const ExrOptions& o, int nc)
{
    const size_t n = size_t(img.width) * img.height;
    std::vector<float> planes(n * nc);
    for (size_t i = 0; i < n; ++i) {
        int c = 0;
        auto put = [&](float v) { planes[size_t(c++) * n + i] = v; };
        for (int k = 0; k < 4; ++k) put(img.rgba[i * 4 + k]);
        if (o.depth) put(img.depth[i]);
        if (o.normal) for (int k = 0; k < 3; ++k) put(img.normal[i * 3 + k]);
        if (img.termCount > 0) {
            for (int k = 0; k < 3; ++k) put(img.albedo[i * 3 + k]);
            for (int j = 0; j < img.termCount; ++j)
                for (int k = 0; k < 3; ++k) put(img.terms[size_t(j) * n * 3 + i * 3 + k]);
        }
    }
    return planes;
}

} // namespace

float linearToSrgb(float x)
{
    x = std::clamp(x, 0.0f, 1.0f);
    return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

namespace {

int srgbCode(float x) { return int(std::lround(linearToSrgb(x) * 255.0f)); }

/// t[k - 1], k = 1 .. 255: the smallest float in [0, 1] whose code srgbCode reaches k, found by
/// bisection over the bit patterns of non-negative floats (ordered as their values).
std::array<float, 255> srgbThresholds()
{
    std::array<float, 255> t{};
    const auto asFloat = [](uint32_t b) { float f; std::memcpy(&f, &b, sizeof f); return f; };
    uint32_t one;
    const float f1 = 1.0f;
    std::memcpy(&one, &f1, sizeof one);
    for (int k = 1; k <= 255; ++k) {
        uint32_t lo = 0, hi = one; // srgbCode(lo) < k <= srgbCode(hi)
        while (hi - lo > 1) {
            const uint32_t mid = lo + (hi - lo) / 2;
            (srgbCode(asFloat(mid)) >= k ? hi : lo) = mid;
        }
        t[size_t(k - 1)] = asFloat(hi);
    }
    return t;
}

} // namespace

namespace {

uint32_t bitsOf(float x) { uint32_t b; std::memcpy(&b, &x, sizeof b); return b; }

/// The thresholds, and where to start counting them for x in [2^-13, 1): floats there fall in
/// buckets of 1/64 of an octave (their exponent and top 6 mantissa bits), and start[b] is the
/// count of thresholds at or below bucket b's lowest float; one or two more compares finish.
struct SrgbTable {
    static constexpr float kLow = 0x1p-13f; ///< below it every code is 0 (t[0] is about 1.5e-4)
    std::array<float, 255> t = srgbThresholds();
    std::array<uint8_t, 13 * 64> start{};
    SrgbTable()
    {
        for (size_t b = 0; b < start.size(); ++b) {
            float lo;
            const uint32_t bits = bitsOf(kLow) + uint32_t(b << 17);
            std::memcpy(&lo, &bits, sizeof lo);
            start[b] = uint8_t(std::upper_bound(t.begin(), t.end(), lo) - t.begin());
        }
    }
};

} // namespace

uint8_t linearToSrgb8(float x)
{
    static const SrgbTable s;
    // the code is the count of thresholds at or below x (srgbCode is non-decreasing in x; a NaN is 0)
    if (!(x >= SrgbTable::kLow)) return 0;
    if (x >= 1.0f) return 255;
    unsigned code = s.start[(bitsOf(x) - bitsOf(SrgbTable::kLow)) >> 17];
    while (code < 255 && s.t[code] <= x) ++code;
    return uint8_t(code);
}

std::string encodeExr(const Image& img, const ExrOptions& o, const std::string& path)
{
    const std::vector<std::string> names = exrChannelNames(img, o);
    const int nc = int(names.size());
    const size_t n = size_t(img.width) * img.height;
    // a layer asked for that the renderer did not fill (RenderOptions::depthLayer, normalLayer)
    if (img.rgba.size() != n * 4 || (o.depth && img.depth.size() != n) || (o.normal && img.normal.size() != n * 3) ||
        (img.termCount > 0 && (img.albedo.size() != n * 3 || img.terms.size() != n * 3 * size_t(img.termCount))))
        throw Error("internal: writeExr " + path + ": the image lacks a layer it is asked to write");
    std::vector<float> planes = channelPlanes(img, o, nc);
    std::vector<half> halves;
    if (!o.floatPixels) {
        halves.resize(planes.size());
        for (size_t i = 0; i < planes.size(); ++i) halves[i] = half(planes[i]);
    }
    matchExrThreadsToTbb();
    try {
        Imf::Header header(img.width, img.height);
        header.compression() = Imf::ZIP_COMPRESSION;
        // zlib level 1: 2x faster than the default 4 for files 4-5% larger (a turntable writes
        // every frame while the next renders)
        header.zipCompressionLevel() = 1;
        for (const auto& [k, v] : o.attributes) header.insert("exshade:" + k, Imf::StringAttribute(v));
        Imf::FrameBuffer fb;
        const Imf::PixelType type = o.floatPixels ? Imf::FLOAT : Imf::HALF;
        const size_t size = o.floatPixels ? sizeof(float) : sizeof(half);
        for (int c = 0; c < nc; ++c) {
            header.channels().insert(names[size_t(c)], Imf::Channel(type));
            char* base = o.floatPixels ? reinterpret_cast<char*>(&planes[size_t(c) * n])
                                       : reinterpret_cast<char*>(&halves[size_t(c) * n]);
            fb.insert(names[size_t(c)], Imf::Slice(type, base, size, size * size_t(img.width)));
        }
        // into memory, written by the caller: a failure to write the file (a full disk) is
        // seen there, where OpenEXR, which writes the line-offset table in OutputFile's
        // destructor, would ignore it
        MemoryStream stream;
        {
            Imf::OutputFile out(stream, header);
            out.setFrameBuffer(fb);
            out.writePixels(img.height);
        }
        return stream.take();
    } catch (const std::exception& e) {
        throw FileError(path, std::string("cannot write EXR: ") + e.what());
    }
}

void writeExr(const std::string& path, const Image& img, const ExrOptions& o)
{
    writeBytes(path, encodeExr(img, o, path), "EXR");
}

std::string encodePng(const Image& img, const std::array<float, 3>& bg, const std::string& path)
{
    std::vector<uint8_t> px(size_t(img.width) * img.height * 3);
    for (size_t i = 0, n = size_t(img.width) * img.height; i < n; ++i) {
        const float a = img.rgba[i * 4 + 3];
        for (int c = 0; c < 3; ++c) {
            const float lin = img.rgba[i * 4 + c] + (1.0f - a) * bg[c]; // premultiplied over
            px[i * 3 + c] = linearToSrgb8(lin);
        }
    }
    return encodePngRgb8(img.width, img.height, px, path);
}

void writePng(const std::string& path, const Image& img, const std::array<float, 3>& bg)
{
    writeBytes(path, encodePng(img, bg, path), "PNG");
}

void writeSlice(const std::string& path, const openvdb::GridBase& grid, int axis, int index)
{
    using namespace openvdb;
    const CoordBBox box = grid.evalActiveVoxelBoundingBox();
    if (box.empty()) throw FileError(path, "grid '" + grid.getName() + "' has no active voxels to slice");
    if (index < box.min()[axis] || index > box.max()[axis])
        throw FileError(path, "slice " + std::to_string(index) + " is outside grid '" + grid.getName() + "' (" +
                                  "xyz"[axis] + " spans " + std::to_string(box.min()[axis]) + ".." + std::to_string(box.max()[axis]) + ")");
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    const int u0 = std::min(a, b), v0 = std::max(a, b); // keep x before y before z
    const int W = box.dim()[u0], H = box.dim()[v0];
    std::vector<uint8_t> px(size_t(W) * H * 3, 0);
    auto coord = [&](int i, int j) {
        Coord c;
        c[axis] = index;
        c[u0] = box.min()[u0] + i;
        c[v0] = box.min()[v0] + j;
        return c;
    };
    if (const auto* fg = dynamic_cast<const FloatGrid*>(&grid)) {
        auto acc = fg->getConstAccessor();
        float lo = INFINITY, hi = -INFINITY;
        for (int j = 0; j < H; ++j)
            for (int i = 0; i < W; ++i) {
                const float v = acc.getValue(coord(i, j));
                if (std::isfinite(v)) { lo = std::min(lo, v); hi = std::max(hi, v); }
            }
        // viridis at five stops
        const float stops[5][3] = {{0.267f, 0.005f, 0.329f}, {0.231f, 0.322f, 0.545f}, {0.129f, 0.569f, 0.549f},
                                   {0.369f, 0.788f, 0.384f}, {0.992f, 0.906f, 0.145f}};
        for (int j = 0; j < H; ++j)
            for (int i = 0; i < W; ++i) {
                const float v = acc.getValue(coord(i, j));
                float t = hi > lo ? (v - lo) / (hi - lo) : 0.0f;
                t = std::isfinite(t) ? std::clamp(t, 0.0f, 1.0f) * 4.0f : 0.0f;
                const int k = std::min(3, int(t));
                const float f = t - k;
                uint8_t* p = &px[(size_t(H - 1 - j) * W + i) * 3];
                for (int c = 0; c < 3; ++c) p[c] = uint8_t(std::lround(255.0f * (stops[k][c] + f * (stops[k + 1][c] - stops[k][c]))));
            }
    } else if (const auto* vg = dynamic_cast<const Vec3SGrid*>(&grid)) {
        auto acc = vg->getConstAccessor();
        for (int j = 0; j < H; ++j)
            for (int i = 0; i < W; ++i) {
                const Vec3s v = acc.getValue(coord(i, j));
                uint8_t* p = &px[(size_t(H - 1 - j) * W + i) * 3];
                for (int c = 0; c < 3; ++c) {
                    const float x = std::isfinite(v[c]) ? std::clamp(0.5f + 0.5f * v[c], 0.0f, 1.0f) : 0.0f;
                    p[c] = uint8_t(std::lround(255.0f * x));
                }
            }
    } else {
        throw FileError(path, "grid '" + grid.getName() + "' is of type " + grid.valueType() + "; slices draw float and vec3s grids");
    }
    writeBytes(path, encodePngRgb8(W, H, px, path), "PNG");
}

ExrContents readExr(const std::string& path)
{
    ExrContents c;
    try {
        matchExrThreadsToTbb();
        Imf::InputFile in(path.c_str());
        const Imf::Header& h = in.header();
        const Imath::Box2i dw = h.dataWindow();
        c.width = dw.max.x - dw.min.x + 1;
        c.height = dw.max.y - dw.min.y + 1;
        if (c.width <= 0 || c.height <= 0 || double(c.width) * c.height > double(1 << 28))
            throw FileError(path, "EXR data window " + std::to_string(c.width) + "x" + std::to_string(c.height) + " is not readable");
        bool anyHalf = false, anyFloat = false;
        for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
            c.channels.push_back(it.name());
            (it.channel().type == Imf::HALF ? anyHalf : anyFloat) = true;
        }
        c.pixelType = anyFloat ? (anyHalf ? "mixed" : "float") : "half";
        for (auto it = h.begin(); it != h.end(); ++it) {
            const std::string name = it.name();
            if (name.rfind("exshade:", 0) != 0) continue;
            if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) c.attributes[name.substr(8)] = s->value();
        }
        const size_t nc = c.channels.size(), n = size_t(c.width) * c.height;
        c.pixels.assign(n * nc, 0.0f);
        Imf::FrameBuffer fb;
        // interleaved, channel order as listed (OpenEXR's: sorted by name); data window at (0,0)
        char* origin = reinterpret_cast<char*>(c.pixels.data()) -
                       (ptrdiff_t(dw.min.x) + ptrdiff_t(dw.min.y) * c.width) * ptrdiff_t(nc * sizeof(float));
        for (size_t k = 0; k < nc; ++k)
            fb.insert(c.channels[k], Imf::Slice(Imf::FLOAT, origin + k * sizeof(float), nc * sizeof(float),
                                                nc * sizeof(float) * size_t(c.width)));
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
    } catch (const FileError&) {
        throw;
    } catch (const std::exception& e) {
        throw FileError(path, std::string("cannot read EXR: ") + e.what());
    }
    return c;
}

} // namespace exshade::image
