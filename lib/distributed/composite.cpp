#include "distributed/composite.h"
#include "common/error.h"
#include "common/progress.h"
#include "render/integrate/ray_sums.h"
#include "render/march/ray_span.h"
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>

namespace exshade::distributed {

using openvdb::BBoxd;
using openvdb::Vec3d;

namespace {

/// A plane of an image: its pixels' values, `channels` a pixel, pixel-interleaved (each term
/// layer is a plane of its own: image/image.h).
struct Plane {
    float* data;
    int channels;
    float& at(size_t pixel, int c) const { return data[pixel * size_t(channels) + size_t(c)]; }
};

/// The planes of `img` for `layout`, in the order they travel: rgba, depth, normal, albedo, the terms.
std::vector<Plane> planesOf(image::Image& img, const FrameLayout& layout)
{
    std::vector<Plane> p{{img.rgba.data(), 4}};
    if (layout.depth) p.push_back({img.depth.data(), 1});
    if (layout.normal) p.push_back({img.normal.data(), 3});
    if (layout.termCount > 0) {
        p.push_back({img.albedo.data(), 3});
        const size_t n = size_t(img.width) * size_t(img.height);
        for (int j = 0; j < layout.termCount; ++j) p.push_back({img.terms.data() + size_t(j) * n * 3, 3});
    }
    return p;
}

/// An image of w x h pixels with the layout's planes, cleared.
image::Image blank(int w, int h, const FrameLayout& layout)
{
    const size_t n = size_t(w) * size_t(h);
    image::Image img;
    img.width = w;
    img.height = h;
    img.termCount = layout.termCount;
    img.rgba.assign(n * 4, 0.0f);
    if (layout.depth) img.depth.assign(n, 0.0f);
    if (layout.normal) img.normal.assign(n * 3, 0.0f);
    if (layout.termCount > 0) {
        img.albedo.assign(n * 3, 0.0f);
        img.terms.assign(n * 3 * size_t(layout.termCount), 0.0f);
    }
    return img;
}

/// Rows [b0, b1) of the ranks' bands of an image of h rows over n ranks: band r.
int bandStart(int h, int n, int r) { return int(int64_t(h) * r / n); }

class Writer {
public:
    void ints(std::initializer_list<int32_t> v)
    {
        for (const int32_t x : v) bytes(&x, sizeof x);
    }
    void bytes(const void* p, size_t n) { out.append(static_cast<const char*>(p), n); }
    std::string out;
};

class Reader {
public:
    Reader(const std::string& s, const char* what) : mS(s), mWhat(what) {}
    bool done() const { return mAt == mS.size(); }
    int32_t integer()
    {
        int32_t x;
        read(&x, sizeof x);
        return x;
    }
    void read(void* p, size_t n)
    {
        if (n > mS.size() - mAt) throw Error(std::string("internal: a truncated ") + mWhat);
        std::memcpy(p, mS.data() + mAt, n);
        mAt += n;
    }

private:
    const std::string& mS;
    const char* mWhat;
    size_t mAt = 0;
};

/// Columns [x0, x0 + xw) of rows [r0, r1) of `img`, appended plane by plane.
void writeRows(Writer& w, image::Image& img, const FrameLayout& layout, int x0, int xw, int r0, int r1)
{
    for (const Plane& p : planesOf(img, layout))
        for (int y = r0; y < r1; ++y)
            w.bytes(&p.at(size_t(y) * size_t(img.width) + size_t(x0), 0), size_t(xw) * size_t(p.channels) * sizeof(float));
}

/// Reads what writeRows wrote into columns [x0, x0 + xw) of rows [r0, r1) of `img`.
void readRows(Reader& r, image::Image& img, const FrameLayout& layout, int x0, int xw, int r0, int r1)
{
    for (const Plane& p : planesOf(img, layout))
        for (int y = r0; y < r1; ++y)
            r.read(&p.at(size_t(y) * size_t(img.width) + size_t(x0), 0), size_t(xw) * size_t(p.channels) * sizeof(float));
}

/// A fragment's rows within a band: rows y0 .. y0 + height - 1, columns x0 .. x0 + width - 1 of
/// the frame, its planes pointing at the first of them (in a fragment of this rank, or in the
/// image a message was read into).
struct Piece {
    int part, x0, y0, width, height;
    std::vector<Plane> planes;
};

/// `planes` moved down `rows` rows of `width` pixels.
std::vector<Plane> offsetRows(std::vector<Plane> planes, int rows, int width)
{
    for (Plane& p : planes) p.data += size_t(rows) * size_t(width) * size_t(p.channels);
    return planes;
}

/// The midpoint of the interval the ray o + t d (index space) spends in `box`; the box's centre's
/// distance along the ray when it misses (a ray grazing an edge).
double orderKey(const Vec3d& o, const Vec3d& d, const BBoxd& box)
{
    double t0, t1;
    if (render::detail::clipRay(o, d, box, t0, t1)) return 0.5 * (t0 + t1);
    return (box.getCenter() - o).dot(d) / d.dot(d);
}

/// Rows [b0, b1) of the frame into `out` (its row 0 the frame's row `row0`): every piece over
/// each of its pixels, front to back (rows in parallel; each pixel's sums in one fixed order, so
/// the result does not depend on the threads).
void compositeBand(const std::vector<Piece>& pieces, const FrameLayout& layout, int b0, int b1, image::Image& out, int row0)
{
    const std::vector<Plane> outPlanes = planesOf(out, layout);
    int channels = 0;
    for (const Plane& p : outPlanes) channels += p.channels;
    const auto& xf = *layout.transform;
    tbb::parallel_for(tbb::blocked_range<int>(b0, b1), [&](const tbb::blocked_range<int>& rows) {
        std::vector<float> acc(static_cast<size_t>(channels));
        std::vector<std::pair<double, size_t>> order;
        std::vector<size_t> row;
        for (int y = rows.begin(); y != rows.end(); ++y) {
            row.clear();
            for (size_t q = 0; q < pieces.size(); ++q)
                if (y >= pieces[q].y0 && y < pieces[q].y0 + pieces[q].height) row.push_back(q);
            if (row.empty()) continue;
            for (int x = 0; x < layout.width; ++x) {
                order.clear();
                for (const size_t q : row) {
                    const Piece& p = pieces[q];
                    if (x < p.x0 || x >= p.x0 + p.width) continue;
                    const size_t i = size_t(y - p.y0) * size_t(p.width) + size_t(x - p.x0);
                    if (p.planes[0].at(i, 3) > 0.0f) order.emplace_back(0.0, q); // (else nothing of it on this ray)
                }
                if (order.empty()) continue;
                if (order.size() > 1) {
                    const render::Ray ray = layout.camera->ray(x + 0.5, y + 0.5);
                    const Vec3d ow(ray.origin.x, ray.origin.y, ray.origin.z), dw(ray.dir.x, ray.dir.y, ray.dir.z);
                    const Vec3d oi = xf.worldToIndex(ow), di = xf.worldToIndex(ow + dw) - oi;
                    for (auto& [key, q] : order) key = orderKey(oi, di, layout.regions[size_t(pieces[q].part)]);
                    std::sort(order.begin(), order.end(), [&](const auto& a, const auto& b) {
                        return a.first < b.first || (a.first == b.first && pieces[a.second].part < pieces[b.second].part);
                    });
                }
                std::fill(acc.begin(), acc.end(), 0.0f);
                for (const auto& [key, q] : order) {
                    const Piece& p = pieces[q];
                    const size_t i = size_t(y - p.y0) * size_t(p.width) + size_t(x - p.x0);
                    const float T = 1.0f - acc[3]; // the transparency in front of the part
                    int k = 0;
                    for (const Plane& pl : p.planes)
                        for (int c = 0; c < pl.channels; ++c, ++k) acc[size_t(k)] += T * pl.at(i, c);
                }
                // the pixel ends as a one-process frame's does (render/integrate/ray_sums.h); the
                // depth and normal sums follow rgba in the planes' order (planesOf)
                const size_t i = size_t(y - row0) * size_t(layout.width) + size_t(x);
                int k = 0;
                for (const Plane& pl : outPlanes) {
                    for (int c = 0; c < pl.channels; ++c) pl.at(i, c) = acc[size_t(k + c)];
                    k += pl.channels;
                }
                const float* sums = &acc[4];
                if (layout.depth) out.depth[i] = render::detail::endDepth(*sums++, acc[3]);
                if (layout.normal) {
                    std::fill_n(&out.normal[i * 3], 3, 0.0f);
                    render::detail::endNormal(sums, &out.normal[i * 3]);
                }
            }
        }
    });
}

} // namespace

Fragment cropFragment(const image::Image& sums, int part)
{
    int x0 = sums.width, y0 = sums.height, x1 = -1, y1 = -1;
    for (int y = 0; y < sums.height; ++y)
        for (int x = 0; x < sums.width; ++x)
            if (sums.rgba[(size_t(y) * size_t(sums.width) + size_t(x)) * 4 + 3] > 0.0f) {
                x0 = std::min(x0, x);
                x1 = std::max(x1, x);
                y0 = std::min(y0, y);
                y1 = std::max(y1, y);
            }
    Fragment f;
    f.part = part;
    FrameLayout layout;
    layout.depth = !sums.depth.empty();
    layout.normal = !sums.normal.empty();
    layout.termCount = sums.termCount;
    if (x1 < 0) {
        f.sums = blank(0, 0, layout);
        return f;
    }
    f.x0 = x0;
    f.y0 = y0;
    f.sums = blank(x1 - x0 + 1, y1 - y0 + 1, layout);
    image::Image& src = const_cast<image::Image&>(sums); // (read only)
    const std::vector<Plane> from = planesOf(src, layout), to = planesOf(f.sums, layout);
    const int w = f.sums.width;
    for (size_t q = 0; q < from.size(); ++q)
        for (int y = y0; y <= y1; ++y)
            std::memcpy(&to[q].at(size_t(y - y0) * size_t(w), 0), &from[q].at(size_t(y) * size_t(sums.width) + size_t(x0), 0),
                        size_t(w) * size_t(from[q].channels) * sizeof(float));
    return f;
}

image::Image composite(const World& world, const std::vector<Fragment>& mine, const FrameLayout& layout, int root,
                       CompositeStats* stats)
{
    const int n = world.size(), H = layout.height, me = world.rank();
    CompositeStats st;
    Timer t;
    // every local phase ends in step(): a rank that fails (a bad message, memory) stops every rank
    // there, none left waiting in the next collective
    // 1. direct send: each rank's rows of every fragment to the rank of their band (this rank's
    // own rows stay where they are)
    std::vector<Piece> pieces;
    std::vector<std::string> out(static_cast<size_t>(n));
    step(world, [&] {
        for (int r = 0; r < n; ++r) {
            const int b0 = bandStart(H, n, r), b1 = bandStart(H, n, r + 1);
            Writer w;
            for (const Fragment& f : mine) {
                const int r0 = std::max(b0, f.y0), r1 = std::min(b1, f.y0 + f.sums.height);
                if (r1 <= r0 || f.sums.width == 0) continue;
                if (r == me) {
                    image::Image& sums = const_cast<image::Image&>(f.sums); // (read only)
                    pieces.push_back({f.part, f.x0, r0, f.sums.width, r1 - r0, offsetRows(planesOf(sums, layout), r0 - f.y0, f.sums.width)});
                    continue;
                }
                w.ints({f.part, f.x0, r0, f.sums.width, r1 - r0});
                writeRows(w, const_cast<image::Image&>(f.sums), layout, 0, f.sums.width, r0 - f.y0, r1 - f.y0);
            }
            st.bytesSent += w.out.size();
            out[size_t(r)] = std::move(w.out);
        }
    });
    const std::vector<std::string> in = world.exchange(std::move(out));
    st.exchangeSeconds = t.seconds();
    t.reset();

    // 2. this rank's band, composited (at the root straight into the frame)
    std::deque<image::Image> received; // (stable addresses: the pieces point into them)
    const int b0 = bandStart(H, n, me), b1 = bandStart(H, n, me + 1);
    image::Image img;
    step(world, [&] {
        for (const std::string& m : in) {
            Reader r(m, "fragment message");
            while (!r.done()) {
                Piece p;
                p.part = r.integer();
                p.x0 = r.integer();
                p.y0 = r.integer();
                p.width = r.integer();
                p.height = r.integer();
                if (p.part < 0 || size_t(p.part) >= layout.regions.size() || p.width <= 0 || p.height <= 0 || p.x0 < 0 ||
                    p.x0 + p.width > layout.width || p.y0 < 0 || p.y0 + p.height > H)
                    throw Error("internal: a fragment outside the frame");
                received.push_back(blank(p.width, p.height, layout));
                readRows(r, received.back(), layout, 0, p.width, 0, p.height);
                p.planes = planesOf(received.back(), layout);
                pieces.push_back(std::move(p));
            }
        }
        img = me == root ? blank(layout.width, H, layout) : blank(layout.width, b1 - b0, layout);
        compositeBand(pieces, layout, b0, b1, img, me == root ? 0 : b0);
        pieces.clear();
        received.clear();
    });
    st.compositeSeconds = t.seconds();
    t.reset();

    // 3. the other bands gathered at the root
    if (n > 1) {
        Writer w;
        step(world, [&] {
            if (me != root) writeRows(w, img, layout, 0, layout.width, 0, img.height);
        });
        st.bytesSent += w.out.size();
        const std::vector<std::string> bands = world.gather(w.out, root);
        step(world, [&] {
            if (me == root)
                for (int r = 0; r < n; ++r) {
                    if (r == root) continue;
                    Reader rd(bands[size_t(r)], "band");
                    readRows(rd, img, layout, 0, layout.width, bandStart(H, n, r), bandStart(H, n, r + 1));
                    if (!rd.done()) throw Error("internal: a band of the wrong size");
                }
        });
        if (me != root) img = image::Image{};
    }
    st.gatherSeconds = t.seconds();
    if (stats) *stats = st;
    return img;
}

} // namespace exshade::distributed
