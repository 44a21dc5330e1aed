// The .vdb structural pre-check (io::checkVdbFile) against planted defects: every field OpenVDB
// would trust — compressed sizes, Blosc chunk headers, counts, metadata lengths, masks — is
// refused with one FileError naming the file before OpenVDB acts on it, and whatever passes the
// check is read by OpenVDB without error. Also the memory bound, and the tools' behaviour on such
// a file (one error line, exit 1, no output left).
#include "common/error.h"
#include "io/vdb_file.h"
#include "io/vdb_write.h"
#include "io/volume.h"
#include "stack/stack_file.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>

using namespace exshade;

namespace {

std::string expectFileError(const std::function<void()>& f)
{
    try {
        f();
    } catch (const FileError& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "not a FileError: " << e.what();
        return "";
    }
    ADD_FAILURE() << "no FileError";
    return "";
}

std::string slurp(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void spit(const std::string& path, const std::string& bytes)
{
    std::ofstream out(path, std::ios::binary);
    out << bytes;
}

/// A vector grid of one fully active leaf with varying values (its values chunk is the last thing
/// in the file), written with `compression`.
std::string oneLeafFile(const std::string& path, uint32_t compression)
{
    auto g = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    g->setName("normal");
    auto a = g->getAccessor();
    for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j)
            for (int k = 0; k < 8; ++k) a.setValueOn(openvdb::Coord(i, j, k), openvdb::Vec3s(float(i), float(j * k), 0.5f));
    openvdb::io::File f(path);
    f.setCompression(compression);
    f.write({g}, openvdb::MetaMap());
    f.close();
    return path;
}

/// Where the 8-byte size field of the file's last compressed chunk is: the one position p whose
/// int64 says exactly the bytes from p + 8 to the end of the file.
size_t lastChunkSizeField(const std::string& bytes)
{
    for (size_t p = bytes.size() - 8; p-- > 0;) {
        int64_t n;
        std::memcpy(&n, &bytes[p], 8);
        if (n > 0 && uint64_t(n) == bytes.size() - p - 8) return p;
    }
    ADD_FAILURE() << "no chunk size field found";
    return 0;
}

template<typename T>
std::string with(std::string bytes, size_t at, T value)
{
    std::memcpy(&bytes[at], &value, sizeof(T));
    return bytes;
}

} // namespace

TEST(VdbCheck, AnInflatedBloscCompressedSizeIsRefusedNamingTheFile)
{
    // The heap-buffer-overflow of issue 10: a leaf's compressed-size field is trusted by
    // bloscFromStream, which allocates that many bytes and lets Blosc read past them.
    const std::string dir = tst::tempDir("vdbblosc");
    const std::string good = slurp(oneLeafFile(dir + "/good.vdb", openvdb::io::COMPRESS_BLOSC));
    io::readVdbFile(dir + "/good.vdb"); // the planted file's original passes and reads
    const size_t at = lastChunkSizeField(good);
    int64_t n;
    std::memcpy(&n, &good[at], 8);
    for (int64_t bad : {n + 1, n - 1, n * 1000, int64_t(1) << 40, int64_t(1) << 62}) {
        const std::string p = dir + "/size" + std::to_string(bad) + ".vdb";
        spit(p, with(good, at, bad));
        const auto msg = expectFileError([&] { io::checkVdbFile(p); });
        EXPECT_NE(msg.find(p), std::string::npos) << msg;
        EXPECT_NE(msg.find("grid 'normal'"), std::string::npos) << msg;
        expectFileError([&] { io::readVdbFile(p); });
    }
    // an uncompressed chunk whose size is not the node's, and INT64_MIN
    for (int64_t bad : {-int64_t(1), std::numeric_limits<int64_t>::min()}) {
        const std::string p = dir + "/neg.vdb";
        spit(p, with(good, at, bad));
        expectFileError([&] { io::checkVdbFile(p); });
    }
}

TEST(VdbCheck, AHalfFloatFlagThatDisagreesWithTheGridTypeIsRefused)
{
    // Found by fuzz_vdb: OpenVDB reads a grid's values by its is_saved_as_half_float metadata,
    // while the descriptor's "_HalfFloat" type suffix told the pre-check to expect halves. With
    // the flag cleared, OpenVDB read an internal node's floats where halves were stored and took
    // the next bytes for a compressed size (an allocation of 140 TB under ASan).
    const std::string dir = tst::tempDir("vdbhalf");
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName("density");
    for (int i = 0; i < 40; ++i) g->getAccessor().setValueOn(openvdb::Coord(i, i / 2, i / 3), float(i) + 0.5f);
    g->setSaveFloatAsHalf(true);
    {
        openvdb::io::File f(dir + "/half.vdb");
        f.write({g}, openvdb::MetaMap());
    }
    const std::string good = slurp(dir + "/half.vdb");
    io::readVdbFile(dir + "/half.vdb"); // as written, checked and read
    // the entry: name, type "bool", size 1, value 1
    const std::string key = std::string("is_saved_as_half_float") + std::string("\x04\0\0\0bool\x01\0\0\0", 12);
    const size_t at = good.find(key);
    ASSERT_NE(at, std::string::npos);
    ASSERT_EQ(good[at + key.size()], 1);
    const std::string p = dir + "/flag-cleared.vdb";
    spit(p, with(good, at + key.size(), uint8_t(0)));
    const auto msg = expectFileError([&] { io::checkVdbFile(p); });
    EXPECT_NE(msg.find(p), std::string::npos) << msg;
    EXPECT_NE(msg.find("is_saved_as_half_float"), std::string::npos) << msg;
}

TEST(VdbCheck, ABloscHeaderThatDisagreesWithItsChunkIsRefused)
{
    const std::string dir = tst::tempDir("vdbbloschdr");
    const std::string good = slurp(oneLeafFile(dir + "/good.vdb", openvdb::io::COMPRESS_BLOSC));
    const size_t chunk = lastChunkSizeField(good) + 8;
    uint32_t nbytes, cbytes;
    std::memcpy(&nbytes, &good[chunk + 4], 4);
    std::memcpy(&cbytes, &good[chunk + 12], 4);
    // the header's compressed size beyond the chunk (Blosc would read past the buffer), its
    // uncompressed size beyond the node, a zero block size, a block table pointing outside
    const std::vector<std::pair<size_t, uint32_t>> defects = {
        {chunk + 12, cbytes + 4096}, {chunk + 12, cbytes - 1}, {chunk + 4, nbytes * 2},
        {chunk + 4, nbytes - 4}, {chunk + 8, 0u}, {chunk + 16, 0xfffffff0u}};
    for (size_t i = 0; i < defects.size(); ++i) {
        const std::string p = dir + "/hdr" + std::to_string(i) + ".vdb";
        spit(p, with(good, defects[i].first, defects[i].second));
        const auto msg = expectFileError([&] { io::checkVdbFile(p); });
        EXPECT_NE(msg.find(p), std::string::npos) << msg;
        EXPECT_NE(msg.find("Blosc"), std::string::npos) << i << ": " << msg;
    }
}

TEST(VdbCheck, AnInflatedZipCompressedSizeIsRefusedBeforeAnyAllocation)
{
    // The 11 GB "hang": unzipFromStream allocates the size field's bytes before reading them.
    const std::string dir = tst::tempDir("vdbzip");
    const std::string good = slurp(oneLeafFile(dir + "/good.vdb", openvdb::io::COMPRESS_ZIP));
    io::readVdbFile(dir + "/good.vdb");
    const size_t at = lastChunkSizeField(good);
    int64_t n;
    std::memcpy(&n, &good[at], 8);
    for (int64_t bad : {n + 1, int64_t(11) << 30, int64_t(1) << 61}) {
        const std::string p = dir + "/zip.vdb";
        spit(p, with(good, at, bad));
        const auto t0 = std::chrono::steady_clock::now();
        const auto msg = expectFileError([&] { io::readVdbFile(p); });
        EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
        EXPECT_NE(msg.find("compressed size"), std::string::npos) << msg;
    }
}

TEST(VdbCheck, EveryFourByteOverwriteIsRefusedOrReadCleanly)
{
    // Property over the whole file: wherever a 4-byte field is overwritten (with all ones, a large
    // count, zero), the check either refuses with a FileError naming the file, or OpenVDB reads the
    // file without error — never a crash, a hang or a runaway allocation.
    const std::string dir = tst::tempDir("vdbflip");
    auto f = openvdb::FloatGrid::create(0.0f);
    f->setName("density");
    auto a = f->getAccessor();
    for (int i = 0; i < 10; ++i) a.setValueOn(openvdb::Coord(i, 3 * i, -2 * i), float(i) + 0.5f);
    auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    v->setName("n");
    v->getAccessor().setValueOn(openvdb::Coord(1, 2, 3), openvdb::Vec3s(0, 0, 1));
    openvdb::MetaMap meta;
    meta.insertMeta("exshade_note", openvdb::StringMetadata("metadata"));
    io::writeVdbAtomically(dir + "/good.vdb", {f, v}, meta);
    const std::string good = slurp(dir + "/good.vdb");
    const std::string p = dir + "/m.vdb";
    size_t refused = 0, read = 0;
    // every byte of the headers and metadata, then every 7th (the node masks are kilobytes long)
    const size_t firstGrid = good.find("Tree_float");
    ASSERT_NE(firstGrid, std::string::npos);
    for (size_t at = 0; at + 4 <= good.size(); at += at < firstGrid + 600 ? 1 : 7) {
        for (uint32_t value : {0xffffffffu, 0x40000000u, 0u}) {
            spit(p, with(good, at, value));
            const auto t0 = std::chrono::steady_clock::now();
            try {
                io::readVdbFile(p);
                ++read;
            } catch (const FileError& e) {
                ++refused;
                ASSERT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
            }
            ASSERT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0) << at;
        }
    }
    EXPECT_GT(refused, 0u);
    EXPECT_GT(read, 0u); // some fields (values, the UUID's digits) are free to change
}

TEST(VdbCheck, CountsAndLengthsBeyondTheFileAreRefused)
{
    const std::string dir = tst::tempDir("vdbcounts");
    openvdb::MetaMap meta;
    meta.insertMeta("note", openvdb::StringMetadata("a string to find"));
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName("density");
    g->getAccessor().setValueOn(openvdb::Coord(0), 1.0f);
    io::writeVdbAtomically(dir + "/good.vdb", {g}, meta);
    const std::string good = slurp(dir + "/good.vdb");
    // the string value's length field sits just before its text
    const size_t text = good.find("a string to find");
    ASSERT_NE(text, std::string::npos);
    spit(dir + "/len.vdb", with(good, text - 4, uint32_t(0x7fffffff)));
    auto msg = expectFileError([&] { io::checkVdbFile(dir + "/len.vdb"); });
    EXPECT_NE(msg.find("metadata"), std::string::npos) << msg;
    // the grid count follows the file metadata: right after that string
    const size_t count = text + std::strlen("a string to find");
    int32_t n;
    std::memcpy(&n, &good[count], 4);
    ASSERT_EQ(n, 1);
    spit(dir + "/count.vdb", with(good, count, int32_t(100000)));
    msg = expectFileError([&] { io::checkVdbFile(dir + "/count.vdb"); });
    EXPECT_NE(msg.find("grid count"), std::string::npos) << msg;
}

TEST(VdbCheck, AFileWhoseTreesWouldNotFitTheMemoryLimitIsRefusedWithTheEstimate)
{
    const std::string dir = tst::tempDir("vdbmem");
    auto g = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    g->setName("spread");
    auto a = g->getAccessor();
    for (int i = 0; i < 8; ++i) a.setValueOn(openvdb::Coord(i * 4096, 0, 0), openvdb::Vec3s(1, 0, 0));
    io::writeVdbAtomically(dir + "/spread.vdb", {g}, openvdb::MetaMap());
    const auto summary = io::checkVdbFile(dir + "/spread.vdb");
    ASSERT_EQ(summary.grids.size(), 1u);
    EXPECT_EQ(summary.grids[0].leafCount, 8u);
    EXPECT_GT(summary.memoryBytes, 8u * 32768u * 16u); // eight upper nodes of 32^3 vector slots
    ::setenv("EXSHADE_MEMORY_LIMIT_MB", "1", 1);
    const auto msg = expectFileError([&] { io::readVdbFile(dir + "/spread.vdb"); });
    ::unsetenv("EXSHADE_MEMORY_LIMIT_MB");
    EXPECT_NE(msg.find("MiB"), std::string::npos) << msg;
    EXPECT_NE(msg.find("limit"), std::string::npos) << msg;
}

TEST(VdbCheck, UnsupportedStructuresAreRefusedByName)
{
    const std::string dir = tst::tempDir("vdbunsupported");
    auto b = openvdb::BoolGrid::create(false);
    b->setName("mask");
    b->getAccessor().setValueOn(openvdb::Coord(0), true);
    io::writeVdbAtomically(dir + "/bool.vdb", {b}, openvdb::MetaMap());
    const auto msg = expectFileError([&] { io::checkVdbFile(dir + "/bool.vdb"); });
    EXPECT_NE(msg.find("Tree_bool_5_4_3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("grid 'mask'"), std::string::npos) << msg;
}

TEST(VdbCheck, ToolsGiveOneErrorLineAndLeaveNoOutputForARefusedFile)
{
    const std::string dir = tst::tempDir("vdbtools");
    const std::string good = slurp(oneLeafFile(dir + "/good.vdb", openvdb::io::COMPRESS_BLOSC));
    const std::string bad = dir + "/bad.vdb";
    spit(bad, with(good, lastChunkSizeField(good), int64_t(1) << 40));
    std::string out;
    EXPECT_EQ(tst::run(tst::bin("exshade-inspect") + " " + bad + " --check", &out), 1) << out;
    EXPECT_NE(out.find("exshade-inspect: error: " + bad), std::string::npos) << out;
    EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " " + bad + " -o " + dir + "/out.vdb --quiet", &out), 1) << out;
    EXPECT_NE(out.find("exshade-prep: error: " + bad), std::string::npos) << out;
    EXPECT_FALSE(tst::exists(dir + "/out.vdb"));
    EXPECT_EQ(tst::run(tst::bin("exshade-render") + " " + bad + " -o " + dir + "/out.exr --res 8,8", &out), 1) << out;
    EXPECT_NE(out.find("exshade-render: error: " + bad), std::string::npos) << out;
    EXPECT_FALSE(tst::exists(dir + "/out.exr"));
}

TEST(ResourceBounds, AbsurdSizesFailBeforeTheWorkWithTheEstimate)
{
    // Under a 64 MiB limit (EXSHADE_MEMORY_LIMIT_MB): an image, a raw volume, a NRRD header and a
    // visible set that would not fit are each refused up front, naming the estimate and the limit,
    // with no output left behind.
    const std::string dir = tst::tempDir("bounds");
    const std::string env = "EXSHADE_MEMORY_LIMIT_MB=64 ";
    std::string out;
    oneLeafFile(dir + "/s.vdb", openvdb::io::COMPRESS_BLOSC);
    EXPECT_EQ(tst::run(env + tst::bin("exshade-render") + " " + dir + "/s.vdb -o " + dir + "/big.exr --res 4000,4000", &out), 2) << out;
    EXPECT_NE(out.find("MiB limit"), std::string::npos) << out;
    EXPECT_FALSE(tst::exists(dir + "/big.exr"));

    spit(dir + "/one.raw", "x");
    EXPECT_EQ(tst::run(env + tst::bin("exshade-prep") + " " + dir + "/one.raw --dims 1000,1000,1000 -o " + dir + "/r.vdb", &out), 1) << out;
    EXPECT_NE(out.find("MiB of memory to import"), std::string::npos) << out;
    EXPECT_NE(out.find(dir + "/one.raw"), std::string::npos) << out;
    EXPECT_FALSE(tst::exists(dir + "/r.vdb"));

    spit(dir + "/huge.nrrd", "NRRD0004\ntype: float\ndimension: 3\nsizes: 60000 60000 1\nendian: little\nencoding: raw\n\nxxxx");
    EXPECT_EQ(tst::run(env + tst::bin("exshade-prep") + " " + dir + "/huge.nrrd -o " + dir + "/n.vdb", &out), 1) << out;
    EXPECT_NE(out.find("MiB of memory to import"), std::string::npos) << out;
    EXPECT_FALSE(tst::exists(dir + "/n.vdb"));

    // a 200^3 cube of u8 that is all visible: 8e6 voxels import in ~100 MiB... under 1 GiB, but
    // its gradient and 8 levels need ~1 GiB more
    std::string cube(200 * 200 * 200, char(200));
    for (size_t i = 0; i < cube.size(); i += 97) cube[i] = char(10);
    spit(dir + "/cube.raw", cube);
    EXPECT_EQ(tst::run("EXSHADE_MEMORY_LIMIT_MB=400 " + tst::bin("exshade-prep") + " " + dir + "/cube.raw --dims 200,200,200 --levels 8 -o " +
                       dir + "/c.vdb --quiet", &out), 1) << out;
    EXPECT_NE(out.find("visible voxels need about"), std::string::npos) << out;
    EXPECT_FALSE(tst::exists(dir + "/c.vdb"));
}

TEST(DenseHeaders, ANiftiWithMoreThanOneVolumeBeyondDimension4IsRefused)
{
    // niftiio's voxel count multiplies all seven dimensions; exshade checked only x, y, z and t,
    // so extra dimensions made its size arithmetic overflow (undefined behaviour under UBSan).
    const std::string dir = tst::tempDir("niftidims");
    auto g = openvdb::FloatGrid::create(0.0f);
    for (int i = 0; i < 4; ++i) g->getAccessor().setValueOn(openvdb::Coord(i, i % 2, i % 3), float(i + 1));
    io::writeDense(dir + "/a.nii", *g, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(3, 1, 2)), "nii");
    std::string bytes = slurp(dir + "/a.nii");
    // dim[0..7] are shorts at byte 40: seven dimensions, t = 1, and 32767 along u, v, w
    const int16_t dims[5] = {7, 1, 32767, 32767, 32767};
    std::memcpy(&bytes[40], &dims[0], 2);
    std::memcpy(&bytes[48], &dims[1], 8);
    spit(dir + "/b.nii", bytes);
    const auto msg = expectFileError([&] { io::readNifti(dir + "/b.nii"); });
    EXPECT_NE(msg.find(dir + "/b.nii"), std::string::npos) << msg;
    EXPECT_NE(msg.find("3D scalar volume"), std::string::npos) << msg;
}

TEST(DenseHeaders, ADegenerateVoxelSpacingIsRefusedNamingTheFile)
{
    // Found by fuzz_nifti: a header spacing of 1e-30 reached OpenVDB's ScaleMap, whose untyped
    // ArithmeticError ("Non-zero scale values required") escaped without naming the file.
    const std::string dir = tst::tempDir("spacing");
    auto g = openvdb::FloatGrid::create(0.0f);
    for (int i = 0; i < 4; ++i) g->getAccessor().setValueOn(openvdb::Coord(i, i % 2, i % 3), float(i + 1));
    io::writeDense(dir + "/a.nii", *g, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(3, 1, 2)), "nii");
    std::string bytes = slurp(dir + "/a.nii");
    const float tiny = 1e-30f; // pixdim[1], the x spacing, is a float at byte 80
    std::memcpy(&bytes[80], &tiny, 4);
    spit(dir + "/tiny.nii", bytes);
    auto msg = expectFileError([&] { io::readNifti(dir + "/tiny.nii"); });
    EXPECT_NE(msg.find(dir + "/tiny.nii"), std::string::npos) << msg;
    EXPECT_NE(msg.find("spacing"), std::string::npos) << msg;
    spit(dir + "/tiny.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1e-6 1e-6 1e-6\nencoding: raw\n\n01234567");
    msg = expectFileError([&] { io::readNrrd(dir + "/tiny.nrrd"); });
    EXPECT_NE(msg.find("spacing"), std::string::npos) << msg;
    // and on the command line
    std::string out;
    spit(dir + "/v.raw", "01234567");
    EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " " + dir + "/v.raw --dims 2,2,2 --spacing 1e-6,1e-6,1e-6 -o " + dir + "/o.vdb", &out), 2) << out;
    EXPECT_NE(out.find("--spacing"), std::string::npos) << out;
}

TEST(DenseHeaders, AnOriginTooManyVoxelStepsAwayIsRefusedNamingTheFile)
{
    // Found by fuzz_nifti_gz: an sform whose origin lies ~1e14 voxel steps out reached OpenVDB,
    // which recovers the scale as map(1,1,1) - map(0,0,0), cancels it to zero and throws an untyped
    // ArithmeticError. Below 1e9 steps the spacing survives to 1e-6 of itself.
    const std::string dir = tst::tempDir("reach");
    const std::string head = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspace: RAS\n"
                             "space directions: (0.001,0,0) (0,0.001,0) (0,0,0.001)\n";
    spit(dir + "/far.nrrd", head + "space origin: (1e14,0,0)\nencoding: raw\n\n01234567");
    auto msg = expectFileError([&] { io::readNrrd(dir + "/far.nrrd"); });
    EXPECT_NE(msg.find(dir + "/far.nrrd"), std::string::npos) << msg;
    EXPECT_NE(msg.find("voxel steps"), std::string::npos) << msg;
    // the same spacing a little under the limit is read, and keeps its spacing
    spit(dir + "/near.nrrd", head + "space origin: (9e5,0,0)\nencoding: raw\n\n01234567");
    const io::Volume v = io::readNrrd(dir + "/near.nrrd");
    EXPECT_NEAR(v.density->transform().voxelSize()[0], 0.001, 1e-9);
    EXPECT_NEAR(v.density->transform().indexToWorld(openvdb::Vec3d(0.0))[0], 9e5, 1e-6);
}

TEST(DenseHeaders, AnAnalyzeHeaderClaimingMoreVoxelsThanItsFileHoldsIsRefused)
{
    // Found by fuzz_nifti (a timeout): without the NIfTI magic, niftiio reads the header as
    // ANALYZE 7.5, for which exshade skipped the size check — a 363-byte file became a
    // 24-million-voxel volume. The image file must now hold what the header claims.
    const std::string dir = tst::tempDir("analyze");
    auto g = openvdb::FloatGrid::create(0.0f);
    for (int i = 0; i < 4; ++i) g->getAccessor().setValueOn(openvdb::Coord(i, i % 2, i % 3), float(i + 1));
    io::writeDense(dir + "/a.nii", *g, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(3, 1, 2)), "nii");
    std::string bytes = slurp(dir + "/a.nii");
    std::memset(&bytes[344], 0, 4); // no magic: ANALYZE
    const int16_t dims[3] = {300, 300, 300};
    std::memcpy(&bytes[42], dims, 6);
    spit(dir + "/b.nii", bytes);
    const auto t0 = std::chrono::steady_clock::now();
    const auto msg = expectFileError([&] { io::readNifti(dir + "/b.nii"); });
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
    EXPECT_NE(msg.find(dir + "/b.nii"), std::string::npos) << msg;
    EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
}

TEST(VdbCheck, ReadingSomeGridsChecksThemAndEveryGridWhenNamesCouldMislead)
{
    // readVdbGrids checks only the grids it reads; a grid it does not read may be corrupt. But
    // when two grids share a name (or one is an instance), OpenVDB's own name lookup could pick
    // another descriptor than the one checked, so then every grid is checked.
    const std::string dir = tst::tempDir("vdbsubset");
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    density->tree().setValue(openvdb::Coord(1, 2, 3), 0.5f);
    auto planted = [&](const std::string& secondName) {
        auto g = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
        g->setName(secondName);
        auto a = g->getAccessor();
        for (int i = 0; i < 8; ++i)
            for (int j = 0; j < 8; ++j)
                for (int k = 0; k < 8; ++k) a.setValueOn(openvdb::Coord(i, j, k), openvdb::Vec3s(float(i), float(j * k), 0.5f));
        const std::string p = dir + "/" + secondName + ".vdb";
        io::writeVdbAtomically(p, openvdb::GridCPtrVec{density, g}, openvdb::MetaMap());
        std::string bytes = slurp(p);
        const size_t at = lastChunkSizeField(bytes); // the second grid's leaf values: the file's last chunk
        int64_t n;
        std::memcpy(&n, &bytes[at], 8);
        spit(p, with(bytes, at, n * 1000));
        return p;
    };
    const std::string apart = planted("normal");
    EXPECT_EQ(io::readVdbGrids(apart, {"density"}).size(), 1u) << "the corrupt grid is neither checked nor read";
    auto msg = expectFileError([&] { io::readVdbGrids(apart, {"density", "normal"}); });
    EXPECT_NE(msg.find("grid 'normal'"), std::string::npos) << msg;
    expectFileError([&] { io::checkVdbFile(apart); });
    const std::string twin = planted("density"); // two grids called density
    msg = expectFileError([&] { io::readVdbGrids(twin, {"density"}); });
    EXPECT_NE(msg.find(twin), std::string::npos) << msg;
}
