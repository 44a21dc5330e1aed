#include "io/vdb_file.h"
#include <openvdb/io/File.h>
#include "common/error.h"
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

namespace exshade::io {

namespace {

class Reader {
public:
    Reader(const std::string& path) : mPath(path), mIn(path, std::ios::binary)
    {
        if (!mIn) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
        mIn.seekg(0, std::ios::end);
        mSize = uint64_t(mIn.tellg());
        mIn.seekg(0);
    }
    uint64_t size() const { return mSize; }
    uint64_t pos() { return uint64_t(mIn.tellg()); }
    void seek(uint64_t p) { mIn.seekg(std::streamoff(p)); }
    template<typename T>
    T read(const char* what)
    {
        need(sizeof(T), what);
        T v;
        mIn.read(reinterpret_cast<char*>(&v), sizeof(T));
        return v;
    }
    void skip(uint64_t n, const char* what)
    {
        need(n, what);
        mIn.seekg(std::streamoff(n), std::ios::cur);
    }
    std::string string(const char* what)
    {
        const uint32_t n = read<uint32_t>(what);
        if (n > (1u << 20)) fail(std::string(what) + " has an impossible length (" + std::to_string(n) + " bytes)");
        need(n, what);
        std::string s(n, '\0');
        mIn.read(&s[0], n);
        return s;
    }
    [[noreturn]] void fail(const std::string& what) const { throw FileError(mPath, "corrupt or truncated .vdb: " + what); }

private:
    void need(uint64_t n, const char* what)
    {
        if (!mIn || pos() + n > mSize) {
            std::ostringstream os;
            os << "truncated .vdb: " << what << " at byte " << (mIn ? pos() : 0) << " runs past the end of the file ("
               << mSize << " bytes)";
            throw FileError(mPath, os.str());
        }
    }
    std::string mPath;
    std::ifstream mIn;
    uint64_t mSize = 0;
};

constexpr int64_t kMagic = 0x56444220;

} // namespace

void checkVdbFile(const std::string& path)
{
    Reader r(path);
    if (r.size() < 8 || r.read<int64_t>("the magic number") != kMagic)
        throw FileError(path, "not an OpenVDB file (no VDB magic number)");
    const uint32_t version = r.read<uint32_t>("the file version");
    if (version < 213 || version > 300) r.fail("unsupported file version " + std::to_string(version));
    r.skip(8, "the library version");
    const char hasOffsets = r.read<char>("the grid-offsets flag");
    if (version >= 220 && version < 222) r.skip(1, "the compression flag");
    r.skip(36, "the file UUID");
    // file metadata
    const int32_t nmeta = r.read<int32_t>("the metadata count");
    if (nmeta < 0 || nmeta > 100000) r.fail("impossible metadata count " + std::to_string(nmeta));
    for (int32_t i = 0; i < nmeta; ++i) {
        r.string("a metadata name");
        r.string("a metadata type");
        const uint32_t n = r.read<uint32_t>("a metadata value size");
        r.skip(n, "a metadata value");
    }
    if (!hasOffsets) return; // old files without offsets: nothing more to walk
    const int32_t ngrids = r.read<int32_t>("the grid count");
    if (ngrids < 0 || ngrids > 100000) r.fail("impossible grid count " + std::to_string(ngrids));
    for (int32_t i = 0; i < ngrids; ++i) {
        const std::string name = r.string("a grid name");
        r.string("a grid type");
        if (version >= 216) r.string("a grid's instance parent");
        const int64_t gridPos = r.read<int64_t>("a grid offset");
        const int64_t blockPos = r.read<int64_t>("a grid's data offset");
        const int64_t endPos = r.read<int64_t>("a grid's end offset");
        const std::string grid = "grid '" + name.substr(0, name.find('\x1e')) + "'";
        if (gridPos < 0 || blockPos < gridPos || endPos < blockPos) r.fail(grid + " has inconsistent offsets");
        if (uint64_t(endPos) > r.size()) {
            std::ostringstream os;
            os << "truncated .vdb: " << grid << " ends at byte " << endPos << ", the file holds " << r.size();
            throw FileError(path, os.str());
        }
        r.seek(uint64_t(endPos));
    }
}

VdbContents readVdbFile(const std::string& path)
{
    checkVdbFile(path);
    VdbContents c;
    try {
        openvdb::io::File file(path);
        file.open(/*delayLoad=*/false);
        c.metadata = file.getMetadata();
        c.grids = file.getGrids();
        file.close();
    } catch (const std::exception& e) {
        throw FileError(path, std::string("cannot read as OpenVDB: ") + e.what());
    }
    return c;
}

} // namespace exshade::io
