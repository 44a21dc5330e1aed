#include "distributed/prep.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/tool.h"
#include "stack/parts.h"
#include "stack/partition.h"
#include <openvdb/io/Stream.h>
#include <algorithm>
#include <optional>
#include <sstream>
#include <unistd.h>

namespace exshade::distributed {

using namespace openvdb;

namespace {

std::string key(const char* what, size_t i) { return std::string(what) + "_" + std::to_string(i); }

/// Grids and metadata as the bytes of a VDB stream (how a plan and a source region travel).
std::string encode(const GridCPtrVec& grids, const MetaMap& meta)
{
    std::ostringstream os(std::ios_base::binary);
    openvdb::io::Stream(os).write(grids, meta);
    return os.str();
}

std::pair<GridPtrVecPtr, MetaMap::Ptr> decode(const std::string& bytes)
{
    std::istringstream is(bytes, std::ios_base::binary);
    openvdb::io::Stream stream(is, /*delayLoad=*/false); // (delayed loading would copy it to a temporary file)
    return {stream.getGrids(), stream.getMetadata()};
}

/// What every rank needs besides its region of the source: the volume's description (a grid
/// without voxels carries the transform), the choices and the parts' boxes.
std::string encodePlan(const io::Volume& v, const classify::Choice& c, const std::vector<CoordBBox>& boxes)
{
    MetaMap m;
    m.insertMeta("source", StringMetadata(v.source));
    m.insertMeta("format", StringMetadata(v.format));
    m.insertMeta("value_transform", StringMetadata(v.valueTransform));
    m.insertMeta("frame", StringMetadata(io::frameName(v.frame)));
    m.insertMeta("frame_source", StringMetadata(v.frameSource));
    m.insertMeta("up", Vec3DMetadata(Vec3d(v.up[0], v.up[1], v.up[2])));
    m.insertMeta("has_data_box", BoolMetadata(bool(v.dataBox)));
    if (v.dataBox) {
        m.insertMeta("data_min", Vec3IMetadata(v.dataBox->min().asVec3i()));
        m.insertMeta("data_max", Vec3IMetadata(v.dataBox->max().asVec3i()));
    }
    m.insertMeta("lo", DoubleMetadata(c.lo));
    m.insertMeta("hi", DoubleMetadata(c.hi));
    m.insertMeta("rule", StringMetadata(c.rule));
    m.insertMeta("min", DoubleMetadata(c.stats.min));
    m.insertMeta("max", DoubleMetadata(c.stats.max));
    m.insertMeta("otsu", DoubleMetadata(c.stats.otsu));
    m.insertMeta("p01", DoubleMetadata(c.stats.p01));
    m.insertMeta("p50", DoubleMetadata(c.stats.p50));
    m.insertMeta("p99", DoubleMetadata(c.stats.p99));
    m.insertMeta("visible_count", Int64Metadata(int64_t(c.visibleCount)));
    m.insertMeta("visible_min", Vec3IMetadata(c.visibleBox.min().asVec3i()));
    m.insertMeta("visible_max", Vec3IMetadata(c.visibleBox.max().asVec3i()));
    m.insertMeta("boxes", Int64Metadata(int64_t(boxes.size())));
    for (size_t i = 0; i < boxes.size(); ++i) {
        m.insertMeta(key("box_min", i), Vec3IMetadata(boxes[i].min().asVec3i()));
        m.insertMeta(key("box_max", i), Vec3IMetadata(boxes[i].max().asVec3i()));
    }
    auto carrier = FloatGrid::create(v.density->background());
    carrier->setTransform(v.density->transform().copy());
    carrier->setName(v.density->getName());
    carrier->setGridClass(v.density->getGridClass());
    return encode(GridCPtrVec{carrier}, m);
}

/// The volume (its density a grid without voxels, to be filled with the rank's region), the
/// choices and the boxes of encodePlan.
void decodePlan(const std::string& bytes, io::Volume& v, classify::Choice& c, std::vector<CoordBBox>& boxes)
{
    auto [grids, meta] = decode(bytes);
    const MetaMap& m = *meta;
    v.density = GridBase::grid<FloatGrid>((*grids).at(0));
    if (!v.density) throw Error("internal: distributed plan without its density grid");
    v.source = m.metaValue<std::string>("source");
    v.format = m.metaValue<std::string>("format");
    v.valueTransform = m.metaValue<std::string>("value_transform");
    v.frame = io::parseFrame(m.metaValue<std::string>("frame"));
    v.frameSource = m.metaValue<std::string>("frame_source");
    const Vec3d up = m.metaValue<Vec3d>("up");
    v.up = {up[0], up[1], up[2]};
    if (m.metaValue<bool>("has_data_box"))
        v.dataBox = CoordBBox(Coord(m.metaValue<Vec3i>("data_min")), Coord(m.metaValue<Vec3i>("data_max")));
    c.lo = m.metaValue<double>("lo");
    c.hi = m.metaValue<double>("hi");
    c.rule = m.metaValue<std::string>("rule");
    c.stats.min = m.metaValue<double>("min");
    c.stats.max = m.metaValue<double>("max");
    c.stats.otsu = m.metaValue<double>("otsu");
    c.stats.p01 = m.metaValue<double>("p01");
    c.stats.p50 = m.metaValue<double>("p50");
    c.stats.p99 = m.metaValue<double>("p99");
    c.visibleCount = uint64_t(m.metaValue<int64_t>("visible_count"));
    c.visibleBox = CoordBBox(Coord(m.metaValue<Vec3i>("visible_min")), Coord(m.metaValue<Vec3i>("visible_max")));
    boxes.resize(size_t(m.metaValue<int64_t>("boxes")));
    for (size_t i = 0; i < boxes.size(); ++i)
        boxes[i] = CoordBBox(Coord(m.metaValue<Vec3i>(key("box_min", i))), Coord(m.metaValue<Vec3i>(key("box_max", i))));
}

/// The source's voxels and tiles within `region`, copied leaf by leaf (not the whole grid).
FloatGrid::Ptr regionOf(const FloatGrid& src, const CoordBBox& region)
{
    auto out = FloatGrid::create(src.background());
    out->setTransform(src.transform().copy());
    out->setName(src.getName());
    out->setGridClass(src.getGridClass());
    if (region.empty()) return out;
    for (auto it = src.tree().cbeginLeaf(); it; ++it)
        if (region.hasOverlap(it->getNodeBoundingBox())) out->tree().addLeaf(new FloatTree::LeafNodeType(*it));
    auto tiles = src.tree().cbeginValueOn();
    tiles.setMaxDepth(FloatTree::ValueOnCIter::LEAF_DEPTH - 1);
    for (auto& it = tiles; it; ++it) {
        CoordBBox b;
        it.getBoundingBox(b);
        b.intersect(region);
        if (!b.empty()) out->tree().fill(b, *it, true);
    }
    out->tree().clip(region);
    return out;
}

/// The parts of `rank`: a contiguous run of the k-d order (neighbours in space), and the bounding
/// box of the source regions they read.
std::vector<size_t> partsOfRank(const stack::PartPlan& plan, int rank, int size, CoordBBox* region)
{
    std::vector<size_t> mine;
    CoordBBox r;
    const size_t n = plan.boxes.size();
    for (size_t i = n * size_t(rank) / size_t(size); i < n * size_t(rank + 1) / size_t(size); ++i) {
        mine.push_back(i);
        r.expand(stack::partRegion(plan, plan.boxes[i]));
    }
    if (region) *region = r;
    return mine;
}

/// A box as six integers (an empty one too: min > max).
void writeBox(std::ostream& os, const CoordBBox& b)
{
    for (int a = 0; a < 3; ++a) os << ' ' << b.min()[a];
    for (int a = 0; a < 3; ++a) os << ' ' << b.max()[a];
}

bool readBox(std::istream& is, CoordBBox& b)
{
    for (int a = 0; a < 3; ++a) is >> b.min()[a];
    for (int a = 0; a < 3; ++a) is >> b.max()[a];
    return bool(is);
}

/// A rank's parts for rank 0: its counts, then the number of parts and each one's index and its
/// active boxes (stack::Part::density, normals).
std::string encodeParts(const std::vector<size_t>& index, const std::vector<stack::Part>& written, uint64_t bytes,
                        uint64_t density, uint64_t normals)
{
    std::ostringstream os;
    os << bytes << ' ' << density << ' ' << normals << ' ' << index.size();
    for (size_t k = 0; k < index.size(); ++k) {
        os << ' ' << index[k];
        writeBox(os, written.at(k).density.value_or(CoordBBox()));
        writeBox(os, written.at(k).normals.value_or(CoordBBox()));
    }
    return os.str();
}

} // namespace

PrepRun prepare(const World& world, const std::string& input, const std::string& output, const stack::PrepOptions& o,
                int parts, const std::string& toolVersion, const std::string& commandLine)
{
    const int root = 0;
    const bool isRoot = world.rank() == root;
    PrepRun run;
    Timer t;
    auto lap = [&](const std::string& stage) {
        run.times.push_back({stage, t.seconds(), world.maximum(peakMemoryBytes())});
        t.reset();
    };
    std::string tag = isRoot ? std::to_string(::getpid()) : std::string();
    world.broadcast(tag, root);

    // 1. one reader: import, the global choices, the partition
    io::Volume source;
    classify::Choice choice;
    std::vector<CoordBBox> boxes;
    std::string plan;
    std::optional<stack::PartWriter> writer;
    step(world, [&] {
        requireDirectoryFor(output); // on every rank: they all write parts there
        if (!isRoot) return;
        o.validate();
        source = io::importVolume(input, o.import);
        choice = stack::chooseFor(source, o);
        boxes = stack::kdPartition(source, choice, stack::storedBounds(choice, source.dataBox, o), parts > 0 ? parts : world.size());
        plan = encodePlan(source, choice, boxes);
        writer.emplace(output, tag, true);
    });
    lap("import, classify and partition (rank 0)");
    world.broadcast(plan, root);
    step(world, [&] {
        if (isRoot) return;
        decodePlan(plan, source, choice, boxes);
        writer.emplace(output, tag, false);
    });
    plan.clear();
    const stack::PartPlan p = stack::planFor(choice, source.density->transform(), source.dataBox, o, boxes);

    // 2. each rank gets the region of the source its parts read
    CoordBBox region;
    const std::vector<size_t> mine = partsOfRank(p, world.rank(), world.size(), &region);
    uint64_t sent = 0;
    step(world, [&] {
        std::string bytes = world.scatter([&](int r) -> std::string {
            if (r == root) return {};
            CoordBBox theirs;
            partsOfRank(p, r, world.size(), &theirs);
            return encode(GridCPtrVec{regionOf(*source.density, theirs)}, MetaMap());
        }, root);
        sent = bytes.size();
        if (isRoot) {
            // (its source as it is when its region holds all of it: one rank)
            if (!region.isInside(source.density->evalActiveVoxelBoundingBox()))
                source.density = regionOf(*source.density, region);
        } else {
            source.density = GridBase::grid<FloatGrid>(decode(bytes).first->at(0));
        }
        if (!source.density) throw Error("internal: a source region that is not a float grid");
    });
    run.sourceBytes = world.maximum(sent);
    lap("send each rank its region");

    // 3. the parts, side by side
    std::vector<size_t> index;
    uint64_t density = 0, normals = 0;
    step(world, [&] {
        run.result = stack::prepareParts(source, o, p, mine, [&](stack::Stack&& part, const CoordBBox& owned, size_t i) {
            part.info.toolVersion = toolVersion;
            part.info.commandLine = commandLine;
            writer->add(part, owned, long(i));
            index.push_back(i);
            density += part.density->activeVoxelCount();
            normals += part.levels[0]->activeVoxelCount();
        });
    });
    source = {};
    lap("classify, gradient and smooth in parts");

    // 4. rank 0 gathers the parts and writes the manifest
    const auto lists = world.gather(encodeParts(index, writer->parts(), writer->bytes(), density, normals), root);
    step(world, [&] {
        if (!isRoot) return;
        std::vector<std::pair<size_t, stack::Part>> all; // (its index in the partition, the part)
        for (const auto& text : lists) {
            std::istringstream is(text);
            uint64_t b = 0, d = 0, n = 0;
            size_t count = 0;
            if (!(is >> b >> d >> n >> count)) throw Error("internal: a rank's list of parts is unreadable");
            run.bytes += b;
            run.densityVoxels += d;
            run.normalVoxels += n;
            for (size_t k = 0; k < count; ++k) {
                size_t i = 0;
                CoordBBox d, n;
                if (!(is >> i) || i >= boxes.size() || !readBox(is, d) || !readBox(is, n))
                    throw Error("internal: a rank's list of parts is unreadable");
                all.push_back({i, {stack::partFileName(output, long(i)), boxes[i], d.empty() ? CoordBBox() : d,
                                   n.empty() ? CoordBBox() : n}});
            }
        }
        std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; }); // the partition's order
        std::vector<stack::Part> ordered;
        for (auto& [i, part] : all) ordered.push_back(std::move(part));
        run.parts = ordered.size();
        writer->setParts(std::move(ordered), run.bytes);
        run.result.stack.info.toolVersion = toolVersion;
        run.result.stack.info.commandLine = commandLine;
        writer->commit(run.result.stack.info, o.smooth.levels);
    });
    lap("write the manifest");
    return run;
}

} // namespace exshade::distributed
