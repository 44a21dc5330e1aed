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
#include <memory>
#include <mutex>
#include <type_traits>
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

/// Where libpng's error message goes before it jumps back to encodePngRgb8.
struct PngSink {
    std::string* out;
    char message[200];
};

/// An 8-bit RGB PNG in memory, into `out` (its capacity kept). `context` names the target in an
/// error. Unfiltered rows at zlib level 1: the previews are written every frame (a viewer, a
/// turntable), and level 1 deflates a Colin27 frame in 0.6x the time of libpng's fast setting
/// (unfiltered, level 3) for a file 4% larger.
void encodePngRgb8(int width, int height, const uint8_t* px, std::string& out, const std::string& context)
{
    out.clear();
    // on the heap: libpng's error function writes the message between setjmp and the jump, which
    // an automatic object of this frame may not see (C's setjmp rules)
    const auto sink = std::make_unique<PngSink>(PngSink{&out, {0}});
    const auto onError = [](png_structp png, png_const_charp message) {
        auto* s = static_cast<PngSink*>(png_get_error_ptr(png));
        std::snprintf(s->message, sizeof s->message, "%s", message ? message : "libpng failed");
        png_longjmp(png, 1);
    };
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, sink.get(), onError, [](png_structp, png_const_charp) {});
    if (!png) throw FileError(context, "cannot write PNG: libpng could not start");
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, nullptr);
        throw FileError(context, "cannot write PNG: libpng could not start");
    }
    // the frames the jump leaves are libpng's and the callbacks below, none with a destructor to
    // run (an exception may not cross them: the write callback turns one into png_error); png
    // and info are not changed after setjmp
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        throw FileError(context, std::string("cannot write PNG: ") + (sink->message[0] ? sink->message : "libpng failed"));
    }
    png_set_write_fn(
        png, sink.get(),
        [](png_structp p, png_bytep data, size_t n) {
            bool appended = false;
            try {
                static_cast<PngSink*>(png_get_io_ptr(p))->out->append(reinterpret_cast<const char*>(data), n);
                appended = true;
            } catch (...) {
            }
            if (!appended) png_error(p, "out of memory for the file's bytes");
        },
        [](png_structp) {});
    png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
    png_set_compression_level(png, 1);
    png_write_info(png, info);
    for (int y = 0; y < height; ++y) png_write_row(png, px + size_t(y) * size_t(width) * 3);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
}

/// An OpenEXR output stream into a string it borrows (cleared first, its capacity kept).
class MemoryStream : public Imf::OStream {
public:
    explicit MemoryStream(std::string& data) : Imf::OStream("memory"), mData(data) { mData.clear(); }
    void write(const char c[], int n) override
    {
        if (mPos == mData.size()) mData.append(c, size_t(n));
        else {
            if (mPos + size_t(n) > mData.size()) mData.resize(mPos + size_t(n));
            std::memcpy(&mData[mPos], c, size_t(n));
        }
        mPos += size_t(n);
    }
    uint64_t tellp() override { return mPos; }
    void seekp(uint64_t pos) override { mPos = size_t(pos); }

private:
    std::string& mData;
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

/// One plane per channel, in exrChannelNames' order, into `planes` (OpenEXR reads each through
/// its own slice): T is float, or uint16_t for half bits.
template <typename T>
void channelPlanes(const Image& img, const ExrOptions& o, int nc, std::vector<T>& planes)
{
    const size_t n = size_t(img.width) * img.height;
    planes.resize(n * size_t(nc));
    T* plane = planes.data();
    // channel by channel, each a strided run of one of the image's buffers (a loop the compiler
    // vectorizes, the conversion to half included)
    const auto copy = [&](const float* src, size_t stride) {
        for (size_t i = 0; i < n; ++i) {
            if constexpr (std::is_same_v<T, float>) plane[i] = src[i * stride];
            else plane[i] = half(src[i * stride]).bits();
        }
        plane += n;
    };
    for (int k = 0; k < 4; ++k) copy(img.rgba.data() + k, 4);
    if (o.depth) copy(img.depth.data(), 1);
    if (o.normal) for (int k = 0; k < 3; ++k) copy(img.normal.data() + k, 3);
    if (img.termCount > 0) {
        for (int k = 0; k < 3; ++k) copy(img.albedo.data() + k, 3);
        for (int j = 0; j < img.termCount; ++j)
            for (int k = 0; k < 3; ++k) copy(img.terms.data() + size_t(j) * n * 3 + k, 3);
    }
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

/// The thresholds (and +inf after them), and where to start counting them for x in [2^-13, 1):
/// floats there fall in buckets of 1/256 of an octave (their exponent and top 8 mantissa bits),
/// and start[b] is the count of thresholds at or below bucket b's lowest float. A bucket is at
/// least 3x narrower than the thresholds' spacing in it (3.06x at the narrowest, in [0.5, 1); 20x
/// and more in sRGB's linear segment), so it holds at most one: one compare finishes.
struct SrgbTable {
    static constexpr float kLow = 0x1p-13f; ///< below it every code is 0 (t[0] is about 1.5e-4)
    static constexpr int kShift = 15;        ///< 23 mantissa bits less the 8 a bucket keeps
    std::array<float, 256> t{};
    std::array<uint8_t, 13 * 256> start{};
    SrgbTable()
    {
        const std::array<float, 255> found = srgbThresholds();
        std::copy(found.begin(), found.end(), t.begin());
        t[255] = INFINITY;
        for (size_t b = 0; b < start.size(); ++b) {
            float lo;
            const uint32_t bits = bitsOf(kLow) + uint32_t(b << kShift);
            std::memcpy(&lo, &bits, sizeof lo);
            start[b] = uint8_t(std::upper_bound(found.begin(), found.end(), lo) - found.begin());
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
    const unsigned code = s.start[(bitsOf(x) - bitsOf(SrgbTable::kLow)) >> SrgbTable::kShift];
    return uint8_t(code + unsigned(s.t[code] <= x));
}

const std::string& ImageEncoder::exr(const Image& img, const ExrOptions& o, const std::string& path)
{
    const std::vector<std::string> names = exrChannelNames(img, o);
    const int nc = int(names.size());
    const size_t n = size_t(img.width) * img.height;
    // a layer asked for that the renderer did not fill (RenderOptions::depthLayer, normalLayer)
    if (img.rgba.size() != n * 4 || (o.depth && img.depth.size() != n) || (o.normal && img.normal.size() != n * 3) ||
        (img.termCount > 0 && (img.albedo.size() != n * 3 || img.terms.size() != n * 3 * size_t(img.termCount))))
        throw Error("internal: writeExr " + path + ": the image lacks a layer it is asked to write");
    if (o.floatPixels) channelPlanes(img, o, nc, mFloats);
    else channelPlanes(img, o, nc, mHalves);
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
            char* base = o.floatPixels ? reinterpret_cast<char*>(&mFloats[size_t(c) * n])
                                       : reinterpret_cast<char*>(&mHalves[size_t(c) * n]);
            fb.insert(names[size_t(c)], Imf::Slice(type, base, size, size * size_t(img.width)));
        }
        // into memory, written by the caller: a failure to write the file (a full disk) is
        // seen there, where OpenEXR, which writes the line-offset table in OutputFile's
        // destructor, would ignore it
        MemoryStream stream(mBytes);
        {
            Imf::OutputFile out(stream, header);
            out.setFrameBuffer(fb);
            out.writePixels(img.height);
        }
        return mBytes;
    } catch (const std::exception& e) {
        throw FileError(path, std::string("cannot write EXR: ") + e.what());
    }
}

const std::string& ImageEncoder::png(const Image& img, const std::array<float, 3>& bg, const std::string& path)
{
    const size_t n = size_t(img.width) * img.height;
    mRgb8.resize(n * 3);
    for (size_t i = 0; i < n; ++i) {
        const float a = img.rgba[i * 4 + 3];
        for (int c = 0; c < 3; ++c) {
            const float lin = img.rgba[i * 4 + c] + (1.0f - a) * bg[c]; // premultiplied over
            mRgb8[i * 3 + c] = linearToSrgb8(lin);
        }
    }
    encodePngRgb8(img.width, img.height, mRgb8.data(), mBytes, path);
    return mBytes;
}

void ImageEncoder::writeExr(const std::string& path, const Image& img, const ExrOptions& o)
{
    writeBytes(path, exr(img, o, path), "EXR");
}

void ImageEncoder::writePng(const std::string& path, const Image& img, const std::array<float, 3>& bg)
{
    writeBytes(path, png(img, bg, path), "PNG");
}

std::string encodeExr(const Image& img, const ExrOptions& o, const std::string& path)
{
    ImageEncoder e;
    return e.exr(img, o, path);
}

std::string encodePng(const Image& img, const std::array<float, 3>& bg, const std::string& path)
{
    ImageEncoder e;
    return e.png(img, bg, path);
}

void writeExr(const std::string& path, const Image& img, const ExrOptions& o) { ImageEncoder().writeExr(path, img, o); }

void writePng(const std::string& path, const Image& img, const std::array<float, 3>& bg) { ImageEncoder().writePng(path, img, bg); }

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
    std::string bytes;
    encodePngRgb8(W, H, px.data(), bytes, path);
    writeBytes(path, bytes, "PNG");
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
