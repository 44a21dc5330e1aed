// exshade tests: the partitioned stack (stack/parts.h). A prep in parts, each part written as
// it is made, reads back as the stack a whole prep writes at the same precision (levels at the
// density's resolution: --coarse-bound 0), bit for bit: density, gradient and every level, on
// noisy volumes, two filters, two estimators, anisotropic voxels and part sizes that do and do
// not divide the volume. Each part alone is a stack whose grids are the whole stack's within its
// owned box grown by the one-voxel halo. A manifest naming a missing part, a path outside its
// parts folder, an absurd part count or overlapping parts is refused naming the manifest; a
// writer that is not committed leaves nothing behind, and a new commit replaces an old stack.
#include "common/error.h"
#include "grids/scenes.h"
#include "io/vdb_file.h"
#include "io/vdb_write.h"
#include "stack/parts.h"
#include "stack/prepare.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <filesystem>

using namespace exshade;
using openvdb::Coord;
using openvdb::CoordBBox;
namespace fs = std::filesystem;

namespace {

struct Case {
    std::string name;
    io::Volume volume;
    stack::PrepOptions options;
};

std::vector<Case> cases()
{
    std::vector<Case> out;
    {
        Case c{"sphere, bilateral, gradient kept", grids::sample(grids::sphere(0.6, 0.3), {36, 36, 36}, 0.05, 3), {}};
        c.options.keepGradient = true;
        out.push_back(std::move(c));
    }
    {
        Case c{"torus, gaussian, cd4, anisotropic", grids::sample(grids::torus(), {40, 34, 30}, 0.08, 5), {}};
        openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
        m.preScale(openvdb::Vec3d(0.6, 0.75, 1.3));
        c.volume.density->setTransform(openvdb::math::Transform::createLinearTransform(m));
        c.options.estimator = gradient::Estimator::CD4;
        c.options.smooth.filter = stack::Filter::Gaussian;
        out.push_back(std::move(c));
    }
    for (auto& c : out) {
        c.options.smooth.levels = 4;
        c.options.coarseBound = 0.0; // levels at the density's resolution, as in parts
    }
    return out;
}

/// Writes a partitioned stack of `c` in parts of `size` to `path`; returns its parts.
std::vector<stack::Part> writeInParts(const Case& c, int size, const std::string& path)
{
    stack::PartWriter writer(path);
    const auto r = stack::prepareInParts(c.volume, c.options, size,
                                         [&](stack::Stack&& part, const CoordBBox& owned) { writer.add(part, owned); });
    writer.commit(r.stack.info, c.options.smooth.levels);
    return writer.parts();
}

void expectSameStack(const stack::Stack& a, const stack::Stack& b, const std::string& what)
{
    EXPECT_EQ(tst::gridDifference(*a.density, *b.density), "") << what << ": density";
    ASSERT_EQ(bool(a.gradient), bool(b.gradient)) << what;
    if (a.gradient) {
        EXPECT_EQ(tst::gridDifference(*a.gradient, *b.gradient), "") << what << ": gradient";
    }
    ASSERT_EQ(a.levels.size(), b.levels.size()) << what;
    for (size_t i = 0; i < a.levels.size(); ++i)
        EXPECT_EQ(tst::gridDifference(*a.levels[i], *b.levels[i]), "") << what << ": level " << i;
}

template<typename GridT>
typename GridT::Ptr clipped(const GridT& g, const CoordBBox& box)
{
    auto c = g.deepCopy();
    c->tree().clip(box);
    return c;
}

/// The partitioned stack at `src` copied to `dst` (its parts to dst's parts folder, the manifest
/// naming them there) with `edit` applied to the manifest's metadata.
void editManifest(const std::string& src, const std::string& dst, const std::function<void(openvdb::MetaMap&)>& edit)
{
    const auto folder = [](const std::string& m) { return (fs::path(m).parent_path() / stack::partsFolderName(m)).string(); };
    fs::copy(folder(src), folder(dst), fs::copy_options::recursive);
    auto meta = io::readVdbMetadata(src).metadata;
    const int n = meta->metaValue<int32_t>("exshade_parts");
    for (int i = 0; i < n; ++i) {
        const std::string key = "exshade_part_" + std::to_string(i) + "_file";
        const std::string f = meta->metaValue<std::string>(key);
        meta->removeMeta(key);
        meta->insertMeta(key, openvdb::StringMetadata(stack::partsFolderName(dst) + f.substr(f.find('/'))));
    }
    edit(*meta);
    io::writeVdbAtomically(dst, openvdb::GridCPtrVec{}, *meta);
}

std::string fileError(const std::string& path)
{
    try {
        stack::readStack(path);
    } catch (const FileError& e) {
        return e.what();
    }
    return "(no error)";
}

} // namespace

TEST(PartitionedStack, ReadsAsTheWholeStackBitForBit)
{
    const std::string dir = tst::tempDir("parts_identity");
    for (auto& c : cases()) {
        stack::writeStack(dir + "/whole.vdb", stack::prepare(c.volume, c.options).stack);
        const stack::Stack whole = stack::readStack(dir + "/whole.vdb");
        for (const int size : {16, 24}) {
            const std::string what = c.name + ", parts of " + std::to_string(size);
            const std::string manifest = dir + "/parts.vdb";
            const auto parts = writeInParts(c, size, manifest);
            EXPECT_GT(parts.size(), 4u) << what;
            ASSERT_TRUE(stack::isStackFile(manifest)) << what;
            const stack::Stack merged = stack::readStack(manifest);
            expectSameStack(whole, merged, what);
            EXPECT_EQ(merged.info.levelSigmas, whole.info.levelSigmas) << what;
            EXPECT_EQ(merged.info.thresholdLo, whole.info.thresholdLo) << what;
            EXPECT_EQ(merged.info.scale, whole.info.scale) << what;
            // each part alone: the whole stack within its owned box and halo
            for (const auto& p : parts) {
                const stack::Stack alone = stack::readStack(stack::partPath(manifest, p));
                CoordBBox held = p.owned;
                held.expand(1);
                stack::Stack expected;
                expected.density = clipped(*whole.density, held);
                if (whole.gradient) expected.gradient = clipped(*whole.gradient, held);
                for (const auto& l : whole.levels) expected.levels.push_back(clipped(*l, held));
                expectSameStack(expected, alone, what + ", " + p.file + " alone");
            }
        }
    }
}

TEST(PartitionedStack, ABrokenManifestIsRefusedNamingItAndThePart)
{
    const std::string dir = tst::tempDir("parts_broken");
    auto c = std::move(cases()[0]);
    c.options.keepGradient = false;
    const std::string manifest = dir + "/s.vdb";
    const auto parts = writeInParts(c, 16, manifest);
    ASSERT_GT(parts.size(), 2u);

    editManifest(manifest, dir + "/missing.vdb", [](openvdb::MetaMap& m) {
        m.removeMeta("exshade_part_1_file");
        m.insertMeta("exshade_part_1_file", openvdb::StringMetadata("missing.parts/part-99999.vdb"));
    });
    std::string e = fileError(dir + "/missing.vdb");
    EXPECT_NE(e.find(dir + "/missing.vdb"), std::string::npos) << e;
    EXPECT_NE(e.find("part 1 (missing.parts/part-99999.vdb)"), std::string::npos) << e;

    editManifest(manifest, dir + "/escape.vdb", [](openvdb::MetaMap& m) {
        m.removeMeta("exshade_part_0_file");
        m.insertMeta("exshade_part_0_file", openvdb::StringMetadata("escape.parts/../s.vdb"));
    });
    e = fileError(dir + "/escape.vdb");
    EXPECT_NE(e.find("is not a file in escape.parts/"), std::string::npos) << e;

    editManifest(manifest, dir + "/many.vdb", [](openvdb::MetaMap& m) {
        m.removeMeta("exshade_parts");
        m.insertMeta("exshade_parts", openvdb::Int32Metadata(1 << 30));
    });
    e = fileError(dir + "/many.vdb");
    EXPECT_NE(e.find("exshade_parts is 1073741824"), std::string::npos) << e;

    editManifest(manifest, dir + "/overlap.vdb", [&](openvdb::MetaMap& m) {
        m.removeMeta("exshade_part_1_min");
        m.removeMeta("exshade_part_1_max");
        m.insertMeta("exshade_part_1_min", openvdb::Vec3IMetadata(parts[0].owned.min().asVec3i()));
        m.insertMeta("exshade_part_1_max", openvdb::Vec3IMetadata(parts[0].owned.max().asVec3i()));
    });
    e = fileError(dir + "/overlap.vdb");
    EXPECT_NE(e.find("parts 0 and 1 own overlapping boxes"), std::string::npos) << e;

    // a part that is not a stack's: one of its levels missing
    editManifest(manifest, dir + "/cut.vdb", [](openvdb::MetaMap&) {});
    tst::rewriteVdb(dir + "/cut.parts/part-00001.vdb", dir + "/cut.parts/part-00001.vdb", tst::withoutGrid("normal_level_2"));
    e = fileError(dir + "/cut.vdb");
    EXPECT_NE(e.find("part 1 (cut.parts/part-00001.vdb): grid 'normal_level_2' is missing"), std::string::npos) << e;
    // and the good one still reads
    EXPECT_NO_THROW(stack::readStack(manifest));
}

TEST(PartitionedStack, AnUncommittedWriterLeavesNothingAndACommitReplacesTheOldStack)
{
    const std::string dir = tst::tempDir("parts_atomic");
    auto c = std::move(cases()[0]);
    c.options.keepGradient = false;
    {
        stack::PartWriter writer(dir + "/s.vdb");
        stack::prepareInParts(c.volume, c.options, 16, [&](stack::Stack&& part, const CoordBBox& owned) { writer.add(part, owned); });
        EXPECT_GT(writer.parts().size(), 0u);
    } // not committed
    EXPECT_TRUE(fs::is_empty(dir));
    const auto first = writeInParts(c, 16, dir + "/s.vdb");
    const auto second = writeInParts(c, 24, dir + "/s.vdb");
    EXPECT_NE(first.size(), second.size());
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(dir)) left.push_back(e.path().filename().string());
    std::sort(left.begin(), left.end());
    EXPECT_EQ(left, (std::vector<std::string>{"s.parts", "s.vdb"}));
    size_t files = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir + "/s.parts")) ++files;
    EXPECT_EQ(files, second.size());
    EXPECT_EQ(stack::partsOf(dir + "/s.vdb", *io::readVdbMetadata(dir + "/s.vdb").metadata).size(), second.size());
}
