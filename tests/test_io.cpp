// Import: every format, voxel types, spacing, value transforms, and rejection of bad files.
#include "common/atomic_file.h"
#include "common/error.h"
#include "io/vdb_file.h"
#include "io/slices.h"
#include "io/volume.h"
#include <nifti1_io.h>
#include "io/vdb_write.h"
#include "stack/stack_file.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <unistd.h>

using namespace exshade;

namespace {

template<typename T>
std::string writeRaw(const std::string& path, const std::vector<T>& v, bool bigEndian, size_t header = 0)
{
    std::ofstream out(path, std::ios::binary);
    std::string pad(header, 'H');
    out.write(pad.data(), std::streamsize(pad.size()));
    for (T x : v) {
        char b[sizeof(T)];
        std::memcpy(b, &x, sizeof(T));
        if (bigEndian) std::reverse(b, b + sizeof(T));
        out.write(b, sizeof(T));
    }
    return path;
}

std::string expectFileError(const std::function<void()>& f)
{
    try {
        f();
    } catch (const FileError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no FileError";
    return "";
}

} // namespace

TEST(Nifti, ReadsColin27WithSpacingAndRange)
{
    const std::string path = "/usr/share/mricron/templates/ch2bet.nii.gz";
    if (!tst::exists(path)) GTEST_SKIP() << path << " is missing: scripts/setup.sh installs mricron-data";
    const auto v = io::readNifti(path);
    ASSERT_TRUE(v.dataBox);
    EXPECT_EQ(v.dataBox->dim(), openvdb::Coord(181, 217, 181));
    EXPECT_NEAR(v.density->voxelSize()[0], 1.0, 1e-6);
    float lo, hi;
    v.density->evalMinMax(lo, hi); // over the active voxels: the background (0) is inactive
    EXPECT_EQ(v.density->background(), 0.0f);
    EXPECT_GT(lo, 0.0f);
    EXPECT_EQ(hi, 133.0f);
    EXPECT_EQ(v.density->getGridClass(), openvdb::GRID_FOG_VOLUME);
    EXPECT_EQ(v.density->getName(), "density");
    EXPECT_EQ(v.up, (std::array<double, 3>{0.0, 0.0, 1.0})) << "Colin27's k axis points superior";
}

TEST(Nifti, TheSformMapsVoxelsToWorldRotationAndFlipIncluded)
{
    // a coronal-like file: i -> right, j -> superior, k -> posterior, with an offset; every voxel
    // centre must land where the sform puts it (not at index times spacing)
    const std::string dir = tst::tempDir("niftisform");
    std::vector<float> vals(4 * 5 * 6, 1.0f);
    vals[7] = 2.0f;
    auto g = io::gridFromDense(vals.data(), {4, 5, 6}, {1, 1, 1}, "mem");
    io::writeDense(dir + "/c.nii", *g, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(3, 4, 5)), "nii");
    const double m[3][4] = {{0.5, 0, 0, -3}, {0, 0, -2.0, 4}, {0, 1.5, 0, 7}};
    {
        nifti_image* nim = nifti_image_read((dir + "/c.nii").c_str(), 1);
        ASSERT_TRUE(nim);
        nim->sform_code = 1;
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) nim->sto_xyz.m[r][c] = r < 3 ? float(m[r][c]) : (c == 3 ? 1.0f : 0.0f);
        nifti_image_write(nim);
        nifti_image_free(nim);
    }
    const auto v = io::readNifti(dir + "/c.nii");
    EXPECT_EQ(v.frame, io::Frame::RAS);
    EXPECT_EQ(v.frameSource, "sform");
    EXPECT_EQ(v.up, (std::array<double, 3>{0.0, 0.0, 1.0})) << "world superior is up";
    for (int k = 0; k < 6; k += 5)
        for (int j = 0; j < 5; j += 4)
            for (int i = 0; i < 4; i += 3) {
                const auto w = v.density->indexToWorld(openvdb::Coord(i, j, k));
                for (int r = 0; r < 3; ++r)
                    EXPECT_NEAR(w[r], m[r][0] * i + m[r][1] * j + m[r][2] * k + m[r][3], 1e-6) << i << "," << j << "," << k;
            }
}

TEST(Nifti, AnisotropicSpacingSurvivesWriteAndRead)
{
    const std::string dir = tst::tempDir("nifti");
    std::vector<float> vals(5 * 6 * 7);
    for (size_t i = 0; i < vals.size(); ++i) vals[i] = float(i % 11);
    auto g = io::gridFromDense(vals.data(), {5, 6, 7}, {0.5, 0.7, 2.5}, "mem");
    const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(4, 5, 6));
    io::writeDense(dir + "/a.nii.gz", *g, box, "nii");
    const auto v = io::readNifti(dir + "/a.nii.gz");
    EXPECT_NEAR(v.density->voxelSize()[0], 0.5, 1e-6);
    EXPECT_NEAR(v.density->voxelSize()[1], 0.7, 1e-6);
    EXPECT_NEAR(v.density->voxelSize()[2], 2.5, 1e-6);
    auto acc = v.density->getConstAccessor();
    for (int k = 0; k < 7; ++k)
        for (int j = 0; j < 6; ++j)
            for (int i = 0; i < 5; ++i) ASSERT_EQ(acc.getValue({i, j, k}), vals[(k * 6 + j) * 5 + i]);
}

namespace {
/// Slices of an array in memory; `changeOnSecondPass` alters one value the second time it is read.
class MemorySlices final : public io::SliceSource {
public:
    MemorySlices(const std::vector<float>& v, std::array<int, 3> dims) : mV(v), mDims(dims) {}
    void rewind() override { mAt = 0, ++mPass; }
    void read(int slices, float* out) override
    {
        const size_t n = size_t(mDims[0]) * mDims[1] * size_t(slices);
        ASSERT_LE(mAt + n, mV.size());
        std::copy(mV.begin() + long(mAt), mV.begin() + long(mAt + n), out);
        if (changeOnSecondPass && mPass == 2 && mAt == 0) out[0] = -1e9f;
        mAt += n;
    }
    bool changeOnSecondPass = false;

private:
    const std::vector<float>& mV;
    std::array<int, 3> mDims;
    size_t mAt = 0;
    int mPass = 0;
};
} // namespace

TEST(Slices, TheGridIsTheWholeVolumesVoxelForVoxel)
{
    // dims that are no multiple of a slab or a leaf; a quarter of the voxels at the minimum
    // (inactive background), the minimum itself in the last slab
    const std::array<int, 3> dims{13, 21, 29};
    std::vector<float> v(size_t(dims[0]) * dims[1] * dims[2]);
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(-3.0f, 5.0f);
    for (float& x : v) x = u(rng) < -1.0f ? -7.0f : u(rng);
    v.back() = -7.0f;
    MemorySlices slices(v, dims);
    const auto streamed = io::gridFromSlices(slices, dims, openvdb::math::Transform::createLinearTransform(0.5), "mem");
    const auto whole = io::gridFromDense(v.data(), dims, {0.5, 0.5, 0.5}, "mem");
    EXPECT_EQ(streamed->background(), -7.0f);
    EXPECT_EQ(streamed->activeVoxelCount(), whole->activeVoxelCount());
    EXPECT_GT(whole->activeVoxelCount(), 0u);
    EXPECT_LT(whole->activeVoxelCount(), v.size());
    EXPECT_EQ(streamed->transform(), whole->transform());
    const auto a = streamed->getConstAccessor(), b = whole->getConstAccessor();
    for (int k = -1; k <= dims[2]; ++k)
        for (int j = -1; j <= dims[1]; ++j)
            for (int i = -1; i <= dims[0]; ++i) {
                const openvdb::Coord c(i, j, k);
                ASSERT_EQ(a.getValue(c), b.getValue(c)) << c;
                ASSERT_EQ(a.isValueOn(c), b.isValueOn(c)) << c;
            }
    // a source whose second pass differs from its first is refused, not half-read
    MemorySlices changing(v, dims);
    changing.changeOnSecondPass = true;
    const auto msg = expectFileError([&] { io::gridFromSlices(changing, dims, openvdb::math::Transform::createLinearTransform(), "mem"); });
    EXPECT_NE(msg.find("changed"), std::string::npos) << msg;
}

TEST(Slices, ARawFileAndItsNiftiGiveTheWholeVolumesGrid)
{
    // a raw file that begins with gzip's magic bytes stays raw; big-endian 16-bit voxels
    const std::string dir = tst::tempDir("slices");
    const std::array<int, 3> dims{17, 9, 19};
    std::vector<uint16_t> raw(size_t(dims[0]) * dims[1] * dims[2]);
    for (size_t i = 0; i < raw.size(); ++i) raw[i] = uint16_t(i % 5 == 0 ? 0 : (i * 7919) % 4001);
    raw[0] = 0x1f8b; // big-endian: the file's first two bytes are 1f 8b
    writeRaw(dir + "/a.raw", raw, true);
    io::ImportOptions o;
    o.dims = dims;
    o.type = io::RawType::U16;
    o.bigEndian = true;
    const auto v = io::readRaw(dir + "/a.raw", o);
    std::vector<float> f(raw.begin(), raw.end());
    const auto whole = io::gridFromDense(f.data(), dims, {1, 1, 1}, "mem");
    EXPECT_EQ(v.density->activeVoxelCount(), whole->activeVoxelCount());
    const auto a = v.density->getConstAccessor(), b = whole->getConstAccessor();
    for (auto it = whole->tree().cbeginValueOn(); it; ++it) ASSERT_EQ(a.getValue(it.getCoord()), *it) << it.getCoord();
    // the same voxels through a .nii.gz
    io::writeDense(dir + "/a.nii.gz", *whole, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(dims[0] - 1, dims[1] - 1, dims[2] - 1)), "nii");
    const auto n = io::readNifti(dir + "/a.nii.gz");
    EXPECT_EQ(n.density->activeVoxelCount(), whole->activeVoxelCount());
    const auto c = n.density->getConstAccessor();
    for (auto it = whole->tree().cbeginValueOn(); it; ++it) ASSERT_EQ(c.getValue(it.getCoord()), *it) << it.getCoord();
}

TEST(Nifti, APairsScaledValuesAndANegativeOffsetAreRead)
{
    // a .hdr/.img pair with scl_slope 2 and scl_inter -5; then the same image behind junk with
    // vox_offset -1 (ANALYZE's "the voxels are the file's last bytes")
    const std::string dir = tst::tempDir("niftipair");
    const std::array<int, 3> dims{7, 6, 11};
    std::vector<float> vals(size_t(dims[0]) * dims[1] * dims[2]);
    for (size_t i = 0; i < vals.size(); ++i) vals[i] = float(i % 9 == 0 ? 0 : int(i % 23));
    auto g = io::gridFromDense(vals.data(), dims, {1, 1, 1}, "mem");
    io::writeDense(dir + "/a.nii", *g, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(dims[0] - 1, dims[1] - 1, dims[2] - 1)), "nii");
    {
        nifti_image* nim = nifti_image_read((dir + "/a.nii").c_str(), 1);
        ASSERT_TRUE(nim);
        nim->scl_slope = 2.0f;
        nim->scl_inter = -5.0f;
        nim->nifti_type = NIFTI_FTYPE_NIFTI1_2;
        ASSERT_EQ(nifti_set_filenames(nim, (dir + "/pair").c_str(), 0, 0), 0);
        nifti_image_write(nim);
        nifti_image_free(nim);
    }
    std::vector<float> scaled(vals.size());
    for (size_t i = 0; i < vals.size(); ++i) scaled[i] = float(double(vals[i]) * 2.0 - 5.0);
    const auto want = io::gridFromDense(scaled.data(), dims, {1, 1, 1}, "mem");
    auto expectSame = [&](const std::string& file) {
        const auto v = io::readNifti(file);
        EXPECT_EQ(v.density->background(), -5.0f) << file;
        EXPECT_EQ(v.density->activeVoxelCount(), want->activeVoxelCount()) << file;
        const auto a = v.density->getConstAccessor();
        for (auto it = want->tree().cbeginValueOn(); it; ++it) ASSERT_EQ(a.getValue(it.getCoord()), *it) << file << " " << it.getCoord();
    };
    expectSame(dir + "/pair.hdr");
    // junk before the voxels, and vox_offset (bytes 108..111 of the header) -1
    ASSERT_EQ(tst::run("cd " + dir + " && (head -c 100 /dev/urandom; cat pair.img) > img.tmp && mv img.tmp pair.img"), 0);
    {
        std::fstream h(dir + "/pair.hdr", std::ios::in | std::ios::out | std::ios::binary);
        const float minusOne = -1.0f;
        h.seekp(108);
        h.write(reinterpret_cast<const char*>(&minusOne), 4);
    }
    expectSame(dir + "/pair.hdr");
}

TEST(Nifti, TruncatedFileIsRejected)
{
    const std::string dir = tst::tempDir("niftitrunc");
    std::vector<float> vals(16 * 16 * 16);
    for (size_t i = 0; i < vals.size(); ++i) vals[i] = float(std::sin(0.37 * double(i)) * 1000.0);
    auto g = io::gridFromDense(vals.data(), {16, 16, 16}, {1, 1, 1}, "mem");
    io::writeDense(dir + "/a.nii", *g, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(15)), "nii");
    ASSERT_EQ(tst::run("truncate -s 5000 " + dir + "/a.nii"), 0);
    const auto msg = expectFileError([&] { io::readNifti(dir + "/a.nii"); });
    EXPECT_NE(msg.find("a.nii"), std::string::npos) << msg;
    EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
    // and compressed: cut a .nii.gz in the middle of its data
    io::writeDense(dir + "/b.nii.gz", *g, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(15)), "nii");
    ASSERT_EQ(tst::run("truncate -s 3000 " + dir + "/b.nii.gz"), 0);
    const auto gz = expectFileError([&] { io::readNifti(dir + "/b.nii.gz"); });
    EXPECT_NE(gz.find("b.nii.gz"), std::string::npos) << gz;
}

TEST(Nrrd, GzipRoundTripKeepsValuesAndSpacing)
{
    const std::string dir = tst::tempDir("nrrd");
    std::vector<float> vals(8 * 9 * 10);
    for (size_t i = 0; i < vals.size(); ++i) vals[i] = float(std::sin(0.1 * double(i)));
    auto g = io::gridFromDense(vals.data(), {8, 9, 10}, {1.0, 1.0, 3.0}, "mem");
    io::writeDense(dir + "/a.nrrd", *g, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(7, 8, 9)), "nrrd");
    const auto v = io::readNrrd(dir + "/a.nrrd");
    EXPECT_NEAR(v.density->voxelSize()[2], 3.0, 1e-9);
    auto acc = v.density->getConstAccessor();
    for (int k = 0; k < 10; ++k)
        for (int j = 0; j < 9; ++j)
            for (int i = 0; i < 8; ++i) ASSERT_EQ(acc.getValue({i, j, k}), vals[(k * 9 + j) * 8 + i]);
}

TEST(Nrrd, CorruptHeaderIsRejected)
{
    const std::string dir = tst::tempDir("nrrdbad");
    std::ofstream(dir + "/bad.nrrd") << "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4\nencoding: raw\n\n";
    const auto msg = expectFileError([&] { io::readNrrd(dir + "/bad.nrrd"); });
    EXPECT_NE(msg.find("bad.nrrd"), std::string::npos) << msg;
}

TEST(Raw, EveryTypeInBothByteOrders)
{
    const std::string dir = tst::tempDir("raw");
    const std::array<int, 3> dims{3, 4, 5};
    auto check = [&](const std::string& path, io::RawType t, bool big, auto sample) {
        io::ImportOptions o;
        o.dims = dims;
        o.type = t;
        o.bigEndian = big;
        o.offset = 7;
        o.spacing = {1, 2, 3};
        const auto v = io::readRaw(path, o);
        auto acc = v.density->getConstAccessor();
        for (int i = 0; i < 60; ++i)
            ASSERT_EQ(acc.getValue({i % 3, (i / 3) % 4, i / 12}), float(sample(i))) << path;
        EXPECT_NEAR(v.density->voxelSize()[1], 2.0, 1e-12);
    };
    for (bool big : {false, true}) {
        const std::string e = big ? "be" : "le";
        std::vector<uint16_t> u16; std::vector<int16_t> i16; std::vector<float> f32; std::vector<double> f64;
        std::vector<uint8_t> u8; std::vector<int32_t> i32; std::vector<int64_t> i64;
        for (int i = 0; i < 60; ++i) {
            u16.push_back(uint16_t(1000 * i)); i16.push_back(int16_t(-300 * i)); f32.push_back(0.25f * i);
            f64.push_back(-1.5 * i); u8.push_back(uint8_t(4 * i)); i32.push_back(-70000 * i); i64.push_back(-5 * int64_t(i));
        }
        check(writeRaw(dir + "/u16" + e, u16, big, 7), io::RawType::U16, big, [&](int i) { return u16[i]; });
        check(writeRaw(dir + "/i16" + e, i16, big, 7), io::RawType::I16, big, [&](int i) { return i16[i]; });
        check(writeRaw(dir + "/f32" + e, f32, big, 7), io::RawType::F32, big, [&](int i) { return f32[i]; });
        check(writeRaw(dir + "/f64" + e, f64, big, 7), io::RawType::F64, big, [&](int i) { return f64[i]; });
        check(writeRaw(dir + "/u8" + e, u8, big, 7), io::RawType::U8, big, [&](int i) { return u8[i]; });
        check(writeRaw(dir + "/i32" + e, i32, big, 7), io::RawType::I32, big, [&](int i) { return i32[i]; });
        check(writeRaw(dir + "/i64" + e, i64, big, 7), io::RawType::I64, big, [&](int i) { return i64[i]; });
    }
}

TEST(Raw, SizeMismatchAndNaNAreRejected)
{
    const std::string dir = tst::tempDir("rawbad");
    std::vector<float> v(60, 1.0f);
    writeRaw(dir + "/a.raw", v, false);
    io::ImportOptions o;
    o.dims = std::array<int, 3>{4, 4, 4};
    o.type = io::RawType::F32;
    auto msg = expectFileError([&] { io::readRaw(dir + "/a.raw", o); });
    EXPECT_NE(msg.find("240 bytes"), std::string::npos) << msg;
    v[17] = NAN;
    writeRaw(dir + "/n.raw", v, false);
    o.dims = std::array<int, 3>{3, 4, 5};
    msg = expectFileError([&] { io::readRaw(dir + "/n.raw", o); });
    EXPECT_NE(msg.find("NaN"), std::string::npos) << msg;
    EXPECT_NE(msg.find("n.raw"), std::string::npos) << msg;
}

TEST(Raw, UpIsPlusYUnlessGivenAndIsStoredAsAUnitVector)
{
    const std::string dir = tst::tempDir("rawup");
    std::vector<float> v(60, 1.0f);
    writeRaw(dir + "/a.raw", v, false);
    io::ImportOptions o;
    o.dims = std::array<int, 3>{3, 4, 5};
    o.type = io::RawType::F32;
    EXPECT_EQ(io::readRaw(dir + "/a.raw", o).up, (std::array<double, 3>{0.0, 1.0, 0.0}));
    o.up = std::array<double, 3>{0.0, 0.0, 2.0};
    EXPECT_EQ(io::readRaw(dir + "/a.raw", o).up, (std::array<double, 3>{0.0, 0.0, 1.0}));
    o.up = std::array<double, 3>{0.0, 0.0, 0.0};
    EXPECT_THROW(io::readRaw(dir + "/a.raw", o), UsageError);
}

TEST(Raw, TheUncHeadLoadsBehindItsHeader)
{
    const std::string path = "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den";
    if (!tst::exists(path)) GTEST_SKIP() << path << " is missing: scripts/setup.sh installs libvolpack1-dev";
    io::ImportOptions o;
    o.dims = std::array<int, 3>{128, 128, 84};
    o.offset = 62;
    const auto v = io::readRaw(path, o);
    EXPECT_GT(v.density->activeVoxelCount(), 100000u);
}

TEST(Vdb, LevelSetBecomesFogAndGridsAreChosenByName)
{
    const std::string dir = tst::tempDir("vdb");
    auto ls = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(10.0f, openvdb::Vec3f(0.0f), 0.5f);
    ls->setName("sphere");
    auto vec = openvdb::Vec3SGrid::create();
    vec->setName("vel");
    io::writeVdbAtomically(dir + "/a.vdb", {vec, ls}, openvdb::MetaMap());
    const auto v = io::readVdb(dir + "/a.vdb", "");
    EXPECT_EQ(v.density->getGridClass(), openvdb::GRID_FOG_VOLUME);
    EXPECT_EQ(v.density->tree().getValue(openvdb::Coord(0)), 1.0f);
    EXPECT_FALSE(v.dataBox);
    auto msg = expectFileError([&] { io::readVdb(dir + "/a.vdb", "nope"); });
    EXPECT_NE(msg.find("no grid named 'nope'"), std::string::npos) << msg;
    msg = expectFileError([&] { io::readVdb(dir + "/a.vdb", "vel"); });
    EXPECT_NE(msg.find("not a float grid"), std::string::npos) << msg;
    std::ofstream(dir + "/junk.vdb") << "this is not a vdb file";
    msg = expectFileError([&] { io::readVdb(dir + "/junk.vdb", ""); });
    EXPECT_NE(msg.find("junk.vdb"), std::string::npos) << msg;
}

TEST(Transform, WindowAndPercentileAreAppliedAndRecorded)
{
    std::vector<float> vals(10 * 10 * 10);
    for (size_t i = 0; i < vals.size(); ++i) vals[i] = float(i);
    io::Volume v;
    v.density = io::gridFromDense(vals.data(), {10, 10, 10}, {1, 1, 1}, "mem");
    io::ImportOptions o;
    o.window = std::array<double, 2>{100.0, 600.0};
    io::applyValueTransform(v, o);
    auto acc = v.density->getConstAccessor();
    EXPECT_FLOAT_EQ(acc.getValue({0, 5, 3}), (350.0f - 100.0f) / 500.0f);
    EXPECT_FLOAT_EQ(acc.getValue({9, 9, 9}), 1.0f);
    EXPECT_EQ(v.valueTransform, "window 100,600");
    io::Volume w;
    w.density = io::gridFromDense(vals.data(), {10, 10, 10}, {1, 1, 1}, "mem");
    io::ImportOptions p;
    p.percentiles = std::array<double, 2>{10.0, 90.0};
    io::applyValueTransform(w, p);
    EXPECT_NE(w.valueTransform.find("percentile 10,90"), std::string::npos);
    auto wacc = w.density->getConstAccessor();
    EXPECT_NEAR(wacc.getValue({0, 0, 5}), 0.5f, 0.01f);
}

TEST(Vdb, ATruncatedFileIsRejectedWherEverItIsCut)
{
    // OpenVDB reads some truncated files without complaint and tries to allocate gigabytes for
    // others; the structural check rejects every cut with one clear message.
    const std::string dir = tst::tempDir("vdbtrunc");
    auto ls = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(20.0f, openvdb::Vec3f(0.0f), 0.5f);
    ls->setName("a");
    auto b = ls->deepCopy();
    b->setName("b");
    openvdb::MetaMap meta;
    meta.insertMeta("note", openvdb::StringMetadata("a file to cut"));
    io::writeVdbAtomically(dir + "/whole.vdb", {ls, b}, meta);
    io::checkVdbFile(dir + "/whole.vdb"); // the whole file passes
    std::string size;
    tst::run("stat -c %s " + dir + "/whole.vdb", &size);
    const long n = std::stol(size);
    for (long cut : {10L, 60L, 100L, 300L, 1000L, n / 2, n - 1}) {
        const std::string p = dir + "/cut" + std::to_string(cut) + ".vdb";
        tst::run("head -c " + std::to_string(cut) + " " + dir + "/whole.vdb > " + p);
        const auto msg = expectFileError([&] { io::checkVdbFile(p); });
        EXPECT_NE(msg.find("cut" + std::to_string(cut) + ".vdb"), std::string::npos) << msg;
        EXPECT_NE(msg.find("truncated"), std::string::npos) << cut << ": " << msg;
        expectFileError([&] { io::readVdb(p, ""); });
    }
}

TEST(AtomicFile, AFailedWriteLeavesNeitherTheTargetNorATemporaryFile)
{
    const std::string dir = tst::tempDir("atomic");
    EXPECT_EQ(temporaryPathFor(dir + "/a.b/c.exr").substr(dir.size()), "/a.b/c.tmp-" + std::to_string(::getpid()) + ".exr");
    EXPECT_EQ(temporaryPathFor("d.x/noext").rfind("d.x/noext.tmp-", 0), 0u);
    const std::string target = dir + "/out.txt";
    EXPECT_THROW(writeAtomically(target, [](const std::string& tmp) {
                     std::ofstream(tmp) << "partial";
                     throw std::runtime_error("disk full");
                 }),
                 FileError);
    std::string listing;
    tst::run("ls -A " + dir, &listing);
    EXPECT_EQ(listing, "") << "left behind: " << listing;
    writeAtomically(target, [](const std::string& tmp) { std::ofstream(tmp) << "whole"; });
    std::ifstream in(target);
    std::string text;
    in >> text;
    EXPECT_EQ(text, "whole");
}
