// The structural walk of a .vdb file (see vdb_file.h). It mirrors, step by step, what OpenVDB 10's
// io::File reads (Archive header, MetaMap::readMeta, GridDescriptor::read, Archive::readGrid,
// Transform::read, Tree/RootNode/InternalNode/LeafNode readTopology and readBuffers,
// io::readCompressedValues, bloscFromStream, unzipFromStream), checking every field before
// OpenVDB would act on it. Nothing is decompressed: Blosc chunks are checked by their header and
// block table, zip chunks by their size.
#include "io/vdb_file.h"
#include "common/error.h"
#include <openvdb/io/File.h>
#include <tbb/parallel_for.h>
#include <openvdb/math/Maps.h>
#include <algorithm>
#include <array>
#include <atomic>
#include <exception>
#include <bitset>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <unistd.h>

namespace exshade::io {

namespace {

constexpr int64_t kMagic = 0x56444220;
constexpr uint32_t kMinVersion = openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION; // 222
constexpr uint32_t kMaxString = 1u << 20;          // names, type names: 1 MiB is generous
constexpr int32_t kMaxCoord = 1 << 29;             // |index coordinate|: box sizes stay below 2^31
constexpr uint64_t kWindow = 1 << 20;        // a grid reader reads this much at a time
constexpr uint64_t kHeaderWindow = 64 << 10;  // the header reader (a few hundred bytes between seeks)
constexpr uint32_t kCompressZip = 0x1, kCompressActiveMask = 0x2, kCompressBlosc = 0x4;

std::string mib(uint64_t bytes)
{
    std::ostringstream os;
    os.precision(bytes >= (100ull << 20) ? 0 : 1);
    os << std::fixed << double(bytes) / double(1 << 20) << " MiB";
    return os.str();
}

/// Sequential reads with every length checked against the end of the file, or of the current
/// grid (setEnd), whichever is nearer. Reads go through one window of the file (pread), so a skip
/// over a leaf's values costs nothing and the walk makes one system call per window, not one per
/// field (std::ifstream's seekg drops its buffer at every skip).
class Reader {
public:
    /// `window`: bytes read at a time (the header's reader reads a few hundred bytes between
    /// seeks, a grid's reader walks megabytes).
    explicit Reader(const std::string& path, uint64_t window = kWindow) : mPath(path), mWindowSize(window)
    {
        mFd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (mFd < 0) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
        struct stat st;
        if (::fstat(mFd, &st) != 0 || !S_ISREG(st.st_mode)) {
            ::close(mFd);
            throw FileError(path, "cannot open: not a regular, seekable file");
        }
        mSize = uint64_t(st.st_size);
        mEnd = mSize;
    }
    ~Reader() { ::close(mFd); }
    Reader(const Reader&) = delete;
    Reader& operator=(const Reader&) = delete;
    const std::string& path() const { return mPath; }
    uint64_t size() const { return mSize; }
    uint64_t pos() const { return mPos; }
    uint64_t remaining() const { return mEnd - mPos; }
    void setEnd(uint64_t end) { mEnd = std::min(end, mSize); }
    void seek(uint64_t p) { mPos = p; }
    template<typename T>
    T read(const char* what)
    {
        T v;
        bytes(reinterpret_cast<char*>(&v), sizeof(T), what);
        return v;
    }
    void bytes(char* dst, uint64_t n, const char* what)
    {
        need(n, what);
        while (n > 0) {
            if (mPos < mWinPos || mPos >= mWinPos + mWinLen) fill(what);
            const uint64_t k = std::min<uint64_t>(n, mWinPos + mWinLen - mPos);
            std::memcpy(dst, mWindow.get() + (mPos - mWinPos), k);
            dst += k;
            n -= k;
            mPos += k;
        }
    }
    void skip(uint64_t n, const char* what)
    {
        need(n, what);
        mPos += n;
    }
    std::string string(const char* what)
    {
        const uint32_t n = read<uint32_t>(what);
        if (n > kMaxString) fail(std::string(what) + " has an impossible length (" + std::to_string(n) + " bytes)");
        std::string s(n, '\0');
        if (n) bytes(&s[0], n, what);
        return s;
    }
    [[noreturn]] void fail(const std::string& what) const
    {
        throw FileError(mPath, "corrupt or truncated .vdb: " + mContext + what);
    }
    void context(const std::string& c) { mContext = c; }

private:
    void need(uint64_t n, const char* what)
    {
        if (n > mEnd - mPos) {
            std::ostringstream os;
            os << "truncated .vdb: " << mContext << what << " (" << n << " bytes) at byte " << mPos
               << " runs past the end of the " << (mEnd < mSize ? "grid (byte " + std::to_string(mEnd) + ")" : "file")
               << " (" << mSize << " bytes)";
            throw FileError(mPath, os.str());
        }
    }
    /// The window from mPos on, up to the nearer end (file or grid); a file that shrank since
    /// it was opened reads short: an error.
    void fill(const char* what)
    {
        const uint64_t want = std::min<uint64_t>(mWindowSize, mEnd > mPos ? mEnd - mPos : 0);
        if (want == 0) fail(std::string("cannot read ") + what + " past the end");
        if (!mWindow) mWindow.reset(new char[mWindowSize]);
        uint64_t got = 0;
        while (got < want) {
            const ssize_t k = ::pread(mFd, mWindow.get() + got, size_t(want - got), off_t(mPos + got));
            if (k < 0 && errno == EINTR) continue;
            if (k <= 0) fail(std::string("cannot read ") + what);
            got += uint64_t(k);
        }
        mWinPos = mPos;
        mWinLen = got;
    }
    std::string mPath;
    int mFd = -1;
    uint64_t mWindowSize;
    std::unique_ptr<char[]> mWindow;
    uint64_t mWinPos = 0, mWinLen = 0;
    uint64_t mSize = 0, mEnd = 0, mPos = 0;
    std::string mContext;
};

/// The value types exshade validates: the standard LeafNode<T,3> trees of OpenVDB's 5-4-3 layout.
struct TreeKind {
    const char* name;
    uint32_t valueSize;   ///< sizeof(ValueType)
    uint32_t halfSize;    ///< bytes per value when stored as half (== valueSize for integer types)
    bool real;            ///< RealToHalf<T>::isReal
};
constexpr TreeKind kTrees[] = {
    {"Tree_float_5_4_3", 4, 2, true},  {"Tree_double_5_4_3", 8, 2, true},
    {"Tree_int32_5_4_3", 4, 4, false}, {"Tree_int64_5_4_3", 8, 8, false},
    {"Tree_vec3i_5_4_3", 12, 12, false}, {"Tree_vec3s_5_4_3", 12, 6, true},
    {"Tree_vec3d_5_4_3", 24, 6, true},
};

const TreeKind* treeKind(const std::string& type)
{
    for (const auto& k : kTrees)
        if (type == k.name) return &k;
    return nullptr;
}

/// A node mask of 2^(3*log2Dim) bits, as NodeMask::load reads it (64-bit words, host order).
struct Mask {
    std::vector<uint64_t> words;
    explicit Mask(int log2Dim) : words((size_t(1) << (3 * log2Dim)) / 64) {}
    uint64_t bytes() const { return words.size() * 8; }
    uint32_t count() const
    {
        uint32_t n = 0;
        for (uint64_t w : words) n += uint32_t(__builtin_popcountll(w));
        return n;
    }
    bool on(uint32_t i) const { return (words[i >> 6] >> (i & 63)) & 1u; }
    void load(Reader& r, const char* what) { r.bytes(reinterpret_cast<char*>(words.data()), bytes(), what); }
    bool intersects(const Mask& o) const
    {
        for (size_t i = 0; i < words.size(); ++i)
            if (words[i] & o.words[i]) return true;
        return false;
    }
    bool operator==(const Mask& o) const { return words == o.words; }
};

/// Fixed-size metadata types (TypedMetadata<T>::readValue reads sizeof(T) bytes whatever the
/// size field says, so the field must say exactly that).
uint32_t fixedMetadataSize(const std::string& type)
{
    static const std::map<std::string, uint32_t> sizes = {
        {"bool", 1},    {"int32", 4},  {"int64", 8},  {"float", 4},  {"double", 8},
        {"vec2i", 8},   {"vec2s", 8},  {"vec2d", 16}, {"vec3i", 12}, {"vec3s", 12},
        {"vec3d", 24},  {"vec4i", 16}, {"vec4s", 16}, {"vec4d", 32}, {"mat4s", 64},
        {"mat4d", 128},
    };
    const auto it = sizes.find(type);
    return it == sizes.end() ? 0 : it->second;
}

/// A Blosc chunk of `n` bytes that must decompress to exactly `expect` bytes: the header's sizes,
/// flags and block table are checked against the chunk (bloscFromStream hands the chunk to
/// blosc_decompress_ctx, which trusts the header's compressed size).
void checkBloscChunk(Reader& r, uint64_t n, uint64_t expect, const char* what, uint64_t alsoExpect = UINT64_MAX)
{
    if (n < 16) r.fail(std::string(what) + ": a Blosc chunk of " + std::to_string(n) + " bytes is shorter than its header");
    if (n > uint64_t(INT32_MAX)) r.fail(std::string(what) + ": Blosc chunk of " + std::to_string(n) + " bytes exceeds Blosc's limit");
    uint8_t h[16];
    r.bytes(reinterpret_cast<char*>(h), 16, what);
    auto u32 = [&](int at) { return uint32_t(h[at]) | uint32_t(h[at + 1]) << 8 | uint32_t(h[at + 2]) << 16 | uint32_t(h[at + 3]) << 24; };
    const uint8_t version = h[0], flags = h[2], typesize = h[3];
    const uint32_t nbytes = u32(4), blocksize = u32(8), cbytes = u32(12);
    std::ostringstream os;
    os << what << ": Blosc chunk header ";
    if (version == 0 || version > 3) { os << "has unknown format version " << int(version); r.fail(os.str()); }
    if (typesize == 0) { os << "has type size 0"; r.fail(os.str()); }
    if (nbytes != expect && nbytes != alsoExpect) { os << "says " << nbytes << " bytes uncompressed, the node holds " << expect; r.fail(os.str()); }
    if (cbytes != n) { os << "says " << cbytes << " bytes compressed, the chunk holds " << n; r.fail(os.str()); }
    const bool memcpyed = flags & 0x2;
    if (memcpyed) {
        if (uint64_t(nbytes) + 16 != cbytes) { os << "marks a stored chunk whose sizes disagree"; r.fail(os.str()); }
        r.skip(n - 16, what);
        return;
    }
    if (nbytes == 0) { r.skip(n - 16, what); return; }
    if (blocksize == 0 || blocksize > nbytes) { os << "has block size " << blocksize << " for " << nbytes << " bytes"; r.fail(os.str()); }
    const uint64_t nblocks = nbytes / blocksize + (nbytes % blocksize ? 1 : 0);
    if (16 + 4 * nblocks > n) { os << "has a block table (" << nblocks << " blocks) larger than the chunk"; r.fail(os.str()); }
    for (uint64_t b = 0; b < nblocks; ++b) {
        const uint32_t start = r.read<uint32_t>(what);
        if (start < 16 + 4 * nblocks || start >= n) { os << "has block " << b << " starting at " << start << ", outside the chunk"; r.fail(os.str()); }
    }
    r.skip(n - 16 - 4 * nblocks, what);
}

/// io::readData: `bytes` of values, zip- or Blosc-compressed or plain.
void checkData(Reader& r, uint32_t compression, uint64_t bytes, const char* what)
{
    if (!(compression & (kCompressBlosc | kCompressZip))) {
        r.skip(bytes, what);
        return;
    }
    const int64_t n = r.read<int64_t>(what);
    if (n <= 0) { // stored uncompressed: the size must be exactly the node's
        if (n != -int64_t(bytes))
            r.fail(std::string(what) + ": an uncompressed chunk of " + std::to_string(n) + " bytes where the node holds " + std::to_string(bytes));
        r.skip(bytes, what);
        return;
    }
    if (uint64_t(n) > r.remaining()) {
        std::ostringstream os;
        os << what << ": compressed size " << n << " exceeds the " << r.remaining() << " bytes left in the grid";
        r.fail(os.str());
    }
    if (compression & kCompressBlosc) checkBloscChunk(r, uint64_t(n), bytes, what);
    else r.skip(uint64_t(n), what); // zlib's uncompress is bounded by the node's size
}

/// io::readCompressedValues for a node of `destCount` values with `valueMask`.
void checkValues(Reader& r, uint32_t compression, const TreeKind& k, bool half, const Mask& valueMask,
                 uint32_t destCount, const char* what)
{
    const int8_t meta = r.read<int8_t>(what);
    if (meta < 0 || meta > 6) r.fail(std::string(what) + ": unknown mask-compression flag " + std::to_string(int(meta)));
    if (meta == 2 || meta == 4 || meta == 5) r.skip(k.valueSize, what); // one inactive value
    if (meta == 5) r.skip(k.valueSize, what);                            // a second one
    if (meta == 3 || meta == 4 || meta == 5) r.skip(valueMask.bytes(), what); // selection mask
    uint32_t count = destCount;
    if ((compression & kCompressActiveMask) && meta != 6) count = valueMask.count();
    if (half && k.real && count == 0) return; // HalfReader reads nothing for no values
    checkData(r, compression, uint64_t(count) * (half ? k.halfSize : k.valueSize), what);
}

struct TreeWalk {
    uint64_t leaves = 0, internal4 = 0, internal5 = 0;
    double activeVoxels = 0;
    std::vector<Mask> leafMasks; // topology order == buffer order
};

void checkInternal(Reader& r, int log2Dim, uint32_t compression, const TreeKind& k, bool half, TreeWalk& w)
{
    Mask childMask(log2Dim), valueMask(log2Dim);
    const char* what = log2Dim == 5 ? "an upper internal node" : "a lower internal node";
    childMask.load(r, what);
    valueMask.load(r, what);
    if (childMask.intersects(valueMask)) r.fail(std::string(what) + " has slots that are both a child and an active tile");
    const uint32_t numValues = uint32_t(1) << (3 * log2Dim);
    checkValues(r, compression, k, half, valueMask, numValues, what);
    const double tileVoxels = log2Dim == 5 ? double(1 << 21) : double(1 << 9); // 128^3, 8^3
    w.activeVoxels += double(valueMask.count()) * tileVoxels;
    (log2Dim == 5 ? w.internal5 : w.internal4) += 1;
    for (uint32_t i = 0; i < numValues; ++i) {
        if (!childMask.on(i)) continue;
        if (log2Dim == 5) {
            checkInternal(r, 4, compression, k, half, w);
        } else {
            Mask leaf(3);
            leaf.load(r, "a leaf node's mask");
            w.leafMasks.push_back(leaf);
            ++w.leaves;
        }
    }
}

/// Tree::readTopology + readBuffers.
void checkTree(Reader& r, uint32_t compression, const TreeKind& k, bool half, TreeWalk& w)
{
    const int32_t buffers = r.read<int32_t>("the tree's buffer count");
    if (buffers != 1) r.fail("the tree's buffer count is " + std::to_string(buffers) + ", not 1");
    r.skip(k.valueSize, "the background value");
    const uint32_t numTiles = r.read<uint32_t>("the root's tile count");
    const uint32_t numChildren = r.read<uint32_t>("the root's child count");
    const uint64_t tileBytes = 12 + k.valueSize + 1, childBytes = 12 + 2 * 4096;
    if (uint64_t(numTiles) * tileBytes > r.remaining() || uint64_t(numChildren) * childBytes > r.remaining())
        r.fail("the root claims " + std::to_string(numTiles) + " tiles and " + std::to_string(numChildren) +
               " children, more than the grid's " + std::to_string(r.remaining()) + " remaining bytes can hold");
    std::set<std::array<int32_t, 3>> keys;
    auto origin = [&](const char* what) {
        std::array<int32_t, 3> c;
        r.bytes(reinterpret_cast<char*>(c.data()), 12, what);
        for (int32_t v : c)
            if (v % 4096 != 0 || v < -kMaxCoord || v > kMaxCoord - 4096)
                r.fail(std::string(what) + " (" + std::to_string(c[0]) + "," + std::to_string(c[1]) + "," +
                       std::to_string(c[2]) + ") is not a root key exshade accepts (multiples of 4096 within +/-2^29)");
        if (!keys.insert(c).second) r.fail(std::string(what) + " repeats a root key");
        return c;
    };
    for (uint32_t t = 0; t < numTiles; ++t) {
        origin("a root tile's origin");
        r.skip(k.valueSize, "a root tile's value");
        const uint8_t active = r.read<uint8_t>("a root tile's state");
        if (active > 1) r.fail("a root tile's active flag is " + std::to_string(active) + ", not 0 or 1");
        if (active) w.activeVoxels += 4096.0 * 4096.0 * 4096.0;
    }
    std::array<int32_t, 3> last{};
    for (uint32_t c = 0; c < numChildren; ++c) {
        const auto o = origin("a root child's origin");
        if (c > 0 && !(last < o)) r.fail("the root's children are not in key order");
        last = o;
        checkInternal(r, 5, compression, k, half, w);
    }
}

void checkBuffers(Reader& r, uint32_t compression, const TreeKind& k, bool half, TreeWalk& w)
{
    for (const Mask& topo : w.leafMasks) {
        Mask m(3);
        m.load(r, "a leaf node's mask");
        if (!(m == topo)) r.fail("a leaf node's value mask differs between the topology and the data");
        checkValues(r, compression, k, half, m, 512, "a leaf node's values");
        w.activeVoxels += m.count();
    }
}

/// MetaMap::readMeta. `delayedLoadCount` receives the leaf count a __delayedload entry claims;
/// `savedAsHalf` the bool "is_saved_as_half_float" (the flag Grid::readTopology and readBuffers
/// read values by; unchanged when absent).
void checkMetadata(Reader& r, const char* owner, int64_t* delayedLoadCount, bool* savedAsHalf = nullptr)
{
    const uint32_t count = r.read<uint32_t>("the metadata count");
    if (uint64_t(count) * 12 > r.remaining())
        r.fail(std::string(owner) + " claims " + std::to_string(count) + " metadata entries, more than the file can hold");
    for (uint32_t i = 0; i < count; ++i) {
        const std::string name = r.string("a metadata name");
        const std::string type = r.string("a metadata type");
        if (savedAsHalf && name == "is_saved_as_half_float" && type != "bool")
            r.fail(std::string(owner) + " has an is_saved_as_half_float entry of type '" + type.substr(0, 32) + "', not bool");
        // OpenVDB's own grid entries: it assigns them later by type (setGridClass and the like),
        // and an entry of another type makes that throw an untyped TypeError
        if (savedAsHalf) {
            static const std::map<std::string, std::string> expected = {
                {"class", "string"}, {"name", "string"}, {"creator", "string"}, {"vector_type", "string"},
                {"is_local_space", "bool"}, {"file_compression", "string"}, {"file_bbox_min", "vec3i"},
                {"file_bbox_max", "vec3i"}, {"file_mem_bytes", "int64"}, {"file_voxel_count", "int64"}};
            const auto it = expected.find(name);
            if (it != expected.end() && it->second != type)
                r.fail(std::string(owner) + " has a '" + name + "' entry of type '" + type.substr(0, 32) + "', not " + it->second);
        }
        const uint32_t n = r.read<uint32_t>("a metadata value size");
        if (type == "string" || !openvdb::Metadata::isRegisteredType(type)) {
            r.skip(n, "a metadata value"); // StringMetadata / UnknownMetadata read n bytes
        } else if (type == "__delayedload") {
            // DelayedLoadMetadata: count, then a mask and a compressed-size table, each stored
            // raw or as one Blosc chunk. Accepted only when well formed and empty of surprises.
            if (n == 0) continue;
            const uint64_t end = r.pos() + n;
            if (n > r.remaining()) r.skip(n, "delayed-load metadata");
            const uint32_t leaves = r.read<uint32_t>("delayed-load metadata");
            for (int part = 0; part < 2; ++part) {
                const uint32_t bytes = r.read<uint32_t>("delayed-load metadata");
                const uint64_t raw = uint64_t(leaves) * (part == 0 ? 1 : 8);
                if (part == 1 && bytes == UINT32_MAX) break;
                if (bytes > end - r.pos()) r.fail("delayed-load metadata holds a chunk larger than itself");
                // OpenVDB pads arrays of 48..128 bytes to 128 before compressing them
                if (bytes > 0) checkBloscChunk(r, bytes, raw, "delayed-load metadata", raw >= 48 && raw < 128 ? 128 : raw);
                else r.skip(raw, "delayed-load metadata");
            }
            if (r.pos() != end) r.fail("delayed-load metadata sizes disagree");
            if (delayedLoadCount) *delayedLoadCount = leaves;
            else r.fail("delayed-load metadata in the file's own metadata");
        } else {
            const uint32_t size = fixedMetadataSize(type);
            if (size == 0) r.fail("metadata of type '" + type + "' is not one exshade reads");
            if (n != size)
                r.fail("a '" + type + "' metadata value says " + std::to_string(n) + " bytes, the type holds " + std::to_string(size));
            if (type == "bool") {
                const uint8_t b = r.read<uint8_t>("a metadata value");
                if (b > 1) r.fail("a bool metadata value is " + std::to_string(b) + ", not 0 or 1");
                if (savedAsHalf && name == "is_saved_as_half_float") *savedAsHalf = b == 1;
            } else {
                r.skip(n, "a metadata value");
            }
        }
    }
}

/// Transform::read: a registered linear map's type name, then its fixed-size fields.
void checkTransform(Reader& r)
{
    const std::string type = r.string("the transform's map type");
    static const std::set<std::string> linear = {
        "AffineMap", "UnitaryMap", "ScaleMap", "UniformScaleMap", "TranslationMap",
        "ScaleTranslateMap", "UniformScaleTranslateMap"};
    if (!linear.count(type)) r.fail("transform map '" + type.substr(0, 64) + "' is not a linear map exshade reads");
    // The maps read only fixed-size fields: let OpenVDB parse a bounded copy to learn the size.
    const uint64_t n = std::min<uint64_t>(r.remaining(), 1024);
    std::string bytes(n, '\0');
    const uint64_t start = r.pos();
    if (n) r.bytes(&bytes[0], n, "the transform");
    std::istringstream is(bytes);
    openvdb::math::MapBase::Ptr map;
    try {
        map = openvdb::math::MapRegistry::createMap(type);
        map->read(is);
    } catch (const std::exception& e) {
        r.fail(std::string("the transform cannot be read: ") + e.what());
    }
    if (!is) r.fail("the transform is truncated");
    const auto used = is.tellg();
    if (used <= 0) r.fail("the transform is truncated");
    const openvdb::Vec3d vs = map->voxelSize(), o = map->applyMap(openvdb::Vec3d(0.0));
    for (int a = 0; a < 3; ++a)
        if (!(std::isfinite(vs[a]) && vs[a] > 0.0 && std::isfinite(o[a])))
            r.fail("the transform's voxel size or origin is not finite and positive");
    r.seek(start + uint64_t(used));
}

struct Descriptor {
    std::string uniqueName, name, type, parent;
    bool half = false;
    int64_t gridPos = 0, blockPos = 0, endPos = 0;
};

/// The file header, the file's metadata and every grid descriptor: what io::File::open reads.
std::vector<Descriptor> checkHeader(Reader& r, VdbSummary& summary)
{
    const std::string& path = r.path();
    if (r.size() < 8 || r.read<int64_t>("the magic number") != kMagic)
        throw FileError(path, "not an OpenVDB file (no VDB magic number)");
    const uint32_t version = r.read<uint32_t>("the file version");
    if (version < kMinVersion || version > openvdb::OPENVDB_FILE_VERSION)
        r.fail("unsupported file version " + std::to_string(version) + " (exshade reads " +
               std::to_string(kMinVersion) + " to " + std::to_string(openvdb::OPENVDB_FILE_VERSION) + ")");
    summary.fileVersion = version;
    r.skip(8, "the library version");
    const char hasOffsets = r.read<char>("the grid-offsets flag");
    char uuid[36];
    r.bytes(uuid, 36, "the file UUID");
    for (int i = 0; i < 36; ++i) {
        const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
        if (dash ? uuid[i] != '-' : !std::isxdigit(static_cast<unsigned char>(uuid[i])))
            r.fail("the file UUID is malformed");
    }
    checkMetadata(r, "the file", nullptr);
    if (!hasOffsets) r.fail("the file has no grid offsets (a streamed .vdb), which exshade does not read");
    const int32_t ngrids = r.read<int32_t>("the grid count");
    if (ngrids < 0 || uint64_t(ngrids) * 40 > r.remaining())
        r.fail("impossible grid count " + std::to_string(ngrids));
    std::vector<Descriptor> descs;
    std::set<std::string> unique;
    for (int32_t i = 0; i < ngrids; ++i) {
        Descriptor d;
        d.uniqueName = r.string("a grid name");
        d.name = d.uniqueName.substr(0, d.uniqueName.find('\x1e'));
        d.type = r.string("a grid type");
        const std::string suffix = "_HalfFloat";
        if (d.type.size() > suffix.size() && d.type.compare(d.type.size() - suffix.size(), suffix.size(), suffix) == 0) {
            d.half = true;
            d.type.resize(d.type.size() - suffix.size());
        }
        d.parent = r.string("a grid's instance parent");
        d.gridPos = r.read<int64_t>("a grid offset");
        d.blockPos = r.read<int64_t>("a grid's data offset");
        d.endPos = r.read<int64_t>("a grid's end offset");
        const std::string grid = "grid '" + d.name.substr(0, 64) + "'";
        if (uint64_t(d.gridPos) != r.pos() || d.blockPos < d.gridPos || d.endPos < d.blockPos)
            r.fail(grid + " has inconsistent offsets");
        if (uint64_t(d.endPos) > r.size()) {
            std::ostringstream os;
            os << "truncated .vdb: " << grid << " ends at byte " << d.endPos << ", the file holds " << r.size();
            throw FileError(path, os.str());
        }
        if (!treeKind(d.type))
            r.fail(grid + " is of type '" + d.type.substr(0, 64) + "', which exshade does not read "
                   "(float, double, int32, int64, vec3i, vec3s and vec3d trees only)");
        if (!unique.insert(d.uniqueName).second) r.fail(grid + " repeats another grid's name");
        if (!d.parent.empty()) {
            const auto parent = std::find_if(descs.begin(), descs.end(), [&](const Descriptor& e) { return e.uniqueName == d.parent; });
            if (parent == descs.end() || !parent->parent.empty() || parent->type != d.type || parent->half != d.half)
                r.fail(grid + " is an instance of '" + d.parent.substr(0, 64) + "', which is not an earlier grid of the same type");
        }
        r.seek(uint64_t(d.endPos));
        descs.push_back(d);
        VdbGridSummary g;
        g.name = d.name;
        g.type = d.type;
        g.half = d.half;
        summary.grids.push_back(g);
    }
    return descs;
}

/// One grid: its metadata, transform and, unless it is an instance, its tree. Fills g's tree
/// figures (an instance's are its parent's, filled by the caller).
void checkGrid(Reader& r, const Descriptor& d, VdbGridSummary& g)
{
    const TreeKind& k = *treeKind(d.type);
    r.context("grid '" + d.name.substr(0, 64) + "': ");
    r.seek(uint64_t(d.gridPos));
    r.setEnd(uint64_t(d.endPos));
    const uint32_t compression = r.read<uint32_t>("the grid's compression flags");
    int64_t delayed = -1;
    bool metaHalf = false;
    checkMetadata(r, "the grid", &delayed, &metaHalf);
    // OpenVDB reads values by the grid metadata's flag, the descriptor names the type by its
    // own: a file whose two disagree (never one OpenVDB writes) would be read as neither
    if (k.real && metaHalf != d.half)
        r.fail(std::string("the grid's is_saved_as_half_float metadata (") + (metaHalf ? "true" : "false or absent") +
               ") disagrees with its type name (" + (d.half ? "" : "no ") + "_HalfFloat suffix)");
    checkTransform(r);
    if (d.parent.empty()) {
        TreeWalk w;
        checkTree(r, compression, k, d.half, w);
        if (r.pos() != uint64_t(d.blockPos)) r.fail("the topology does not end at the grid's data offset");
        checkBuffers(r, compression, k, d.half, w);
        if (delayed >= 0 && uint64_t(delayed) != w.leaves)
            r.fail("delayed-load metadata describes " + std::to_string(delayed) + " leaves, the tree has " + std::to_string(w.leaves));
        const uint64_t slot = std::max<uint64_t>(8, (k.valueSize + 7) / 8 * 8);
        g.leafCount = w.leaves;
        g.activeVoxels = w.activeVoxels;
        g.memoryBytes = w.leaves * (512 * uint64_t(k.valueSize) + 192) +
                        w.internal4 * (4096 * slot + 1100) + w.internal5 * (32768 * slot + 8300) +
                        32768 * uint64_t(k.valueSize) * 2; // read scratch for one upper node
    }
    if (r.pos() != uint64_t(d.endPos)) r.fail("the grid's data does not end at its end offset");
}

/// Checks the grids `which` (indices into descs, with the parents of instances among them), in
/// parallel, one Reader each; throws the error of the first failing grid in file order, so the
/// message does not depend on the thread count. Instances take their parent's tree figures.
void checkGrids(const std::string& path, const std::vector<Descriptor>& descs, const std::vector<size_t>& which,
                VdbSummary& summary)
{
    std::vector<std::exception_ptr> errors(which.size());
    std::atomic<size_t> firstFailure{which.size()}; // grids after it need not be checked
    tbb::parallel_for(size_t(0), which.size(), [&](size_t i) {
        if (i > firstFailure.load()) return;
        try {
            Reader r(path);
            checkGrid(r, descs[which[i]], summary.grids[which[i]]);
        } catch (...) {
            errors[i] = std::current_exception();
            size_t f = firstFailure.load();
            while (i < f && !firstFailure.compare_exchange_weak(f, i)) {}
        }
    }, tbb::simple_partitioner());
    for (const auto& e : errors)
        if (e) std::rethrow_exception(e);
    for (size_t i : which) {
        const Descriptor& d = descs[i];
        if (d.parent.empty()) continue;
        for (size_t j = 0; j < descs.size(); ++j)
            if (descs[j].uniqueName == d.parent) {
                summary.grids[i].leafCount = summary.grids[j].leafCount;
                summary.grids[i].activeVoxels = summary.grids[j].activeVoxels;
            }
    }
}

/// The checked grids' memory estimate against the limit.
void checkMemory(const std::string& path, VdbSummary& summary)
{
    summary.memoryBytes = 0;
    for (const auto& g : summary.grids) summary.memoryBytes += g.memoryBytes;
    const uint64_t limit = memoryLimitBytes();
    if (summary.memoryBytes > limit)
        throw FileError(path, "loading its grids needs about " + mib(summary.memoryBytes) + " of memory, more than the " +
                                  mib(limit) + " limit (physical memory, or EXSHADE_MEMORY_LIMIT_MB)");
}

/// The indices of `names` among the descriptors, and the indices to check. A subset is checked
/// only when OpenVDB's own name lookup (io::File::findDescriptor: a multimap on the name without
/// its suffix, "name[N]" syntax, an instance's parent looked up the same way) cannot pick another
/// descriptor than the one found here: when no two grids share a name, none is an instance and
/// no name carries brackets. Any other file has every grid checked, as checkVdbFile does.
std::vector<size_t> gridIndices(const std::string& path, const std::vector<Descriptor>& descs, const std::vector<std::string>& names,
                                std::vector<size_t>& byName)
{
    byName.clear();
    bool plain = true;
    std::set<std::string> seen;
    for (const auto& d : descs)
        if (!d.parent.empty() || d.name.find('[') != std::string::npos || !seen.insert(d.name).second) plain = false;
    for (const auto& n : names) {
        if (n.find('[') != std::string::npos || n.find('\x1e') != std::string::npos) plain = false;
        size_t i = 0;
        while (i < descs.size() && descs[i].name != n) ++i;
        if (i == descs.size()) throw FileError(path, "grid '" + n + "' is missing");
        byName.push_back(i);
    }
    if (plain) {
        std::set<size_t> set(byName.begin(), byName.end());
        return {set.begin(), set.end()};
    }
    std::vector<size_t> all(descs.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    return all;
}

} // namespace

uint64_t memoryLimitBytes()
{
    if (const char* env = std::getenv("EXSHADE_MEMORY_LIMIT_MB")) {
        char* end = nullptr;
        const unsigned long long mb = std::strtoull(env, &end, 10);
        if (end != env && *end == '\0' && mb > 0 && mb < (1ull << 40)) return mb << 20;
    }
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    if (pages > 0 && page > 0) return uint64_t(pages) * uint64_t(page);
    return uint64_t(1) << 34;
}

VdbSummary checkVdbFile(const std::string& path)
{
    VdbSummary summary;
    std::vector<Descriptor> descs;
    {
        Reader r(path, kHeaderWindow);
        descs = checkHeader(r, summary);
    }
    std::vector<size_t> all(descs.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    checkGrids(path, descs, all, summary);
    checkMemory(path, summary);
    return summary;
}

namespace {
/// The checked header (and, with `grids`, every grid), then OpenVDB's reading of the file
/// metadata and, with `grids`, of every grid, in one open.
VdbContents readChecked(const std::string& path, bool grids)
{
    VdbContents c;
    if (grids) {
        c.summary = checkVdbFile(path);
    } else {
        Reader r(path, kHeaderWindow);
        checkHeader(r, c.summary); // io::File::open reads no further
    }
    try {
        openvdb::io::File file(path);
        file.open(/*delayLoad=*/false);
        c.metadata = file.getMetadata();
        if (grids) c.grids = file.getGrids();
        file.close();
    } catch (const std::exception& e) {
        throw FileError(path, std::string("cannot read as OpenVDB: ") + e.what());
    }
    return c;
}
} // namespace

VdbContents readVdbMetadata(const std::string& path) { return readChecked(path, false); }

openvdb::GridPtrVec readVdbGrids(const std::string& path, const std::vector<std::string>& names)
{
    VdbSummary summary;
    std::vector<Descriptor> descs;
    {
        Reader r(path, kHeaderWindow);
        descs = checkHeader(r, summary);
    }
    std::vector<size_t> byName;
    const std::vector<size_t> which = gridIndices(path, descs, names, byName);
    checkGrids(path, descs, which, summary); // only the grids read (every grid when names could mislead)
    // the memory of what is read: each name's tree once per name, an instance's its parent's
    // (each io::File reads the parent's whole tree again), the largest grid of the parent's name
    VdbSummary reading;
    for (size_t i : byName) {
        VdbGridSummary g = summary.grids[i];
        if (!descs[i].parent.empty()) {
            const std::string parent = descs[i].parent.substr(0, descs[i].parent.find('\x1e'));
            for (size_t j = 0; j < descs.size(); ++j)
                if (descs[j].name == parent) g.memoryBytes = std::max(g.memoryBytes, summary.grids[j].memoryBytes);
        }
        reading.grids.push_back(g);
    }
    checkMemory(path, reading);
    openvdb::GridPtrVec grids(names.size());
    std::vector<std::string> errors(names.size());
    tbb::parallel_for(size_t(0), names.size(), [&](size_t i) {
        try {
            openvdb::io::File file(path);
            file.open(/*delayLoad=*/false);
            grids[i] = file.readGrid(names[i]); // OpenVDB's lookup, which gridIndices allows for
            file.close();
        } catch (const std::exception& e) {
            errors[i] = std::string("cannot read grid '") + names[i] + "' as OpenVDB: " + e.what();
        }
    }, tbb::simple_partitioner());
    for (const auto& e : errors)
        if (!e.empty()) throw FileError(path, e);
    return grids;
}

VdbContents readVdbFile(const std::string& path) { return readChecked(path, true); }

} // namespace exshade::io
