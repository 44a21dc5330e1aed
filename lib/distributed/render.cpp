#include "distributed/render.h"
#include "common/error.h"
#include <algorithm>
#include <sstream>

namespace exshade::distributed {

using namespace openvdb;

namespace {

/// Part i of the manifest read as a stack, checked to be on `transform` (when given) with every
/// level on its density's grid.
std::shared_ptr<stack::Stack> readPartOn(const std::string& path, const stack::Manifest& m, size_t i,
                                         const math::Transform* transform)
{
    auto s = std::make_shared<stack::Stack>(stack::readPart(path, m, i));
    const std::string where = "part " + std::to_string(i) + " (" + m.parts[i].file + ")";
    if (transform && s->density->transform() != *transform)
        throw FileError(path, where + ": its density is not on the transform of the rank's first part");
    for (const auto& level : s->levels)
        if (level->transform() != s->density->transform())
            throw FileError(path, where + ": grid '" + level->getName() +
                                      "' is not on the density's grid (a part holds every grid at one resolution)");
    return s;
}

/// The level grids of `s` replaced by empty grids of the same name and transform: once a Scene's
/// normal pack is built, the renderer reads only their count.
void releaseLevels(stack::Stack& s)
{
    for (auto& level : s.levels) {
        auto empty = Vec3SGrid::create(Vec3s(0.0f));
        empty->setTransform(level->transform().copy());
        empty->setName(level->getName());
        empty->setVectorType(level->getVectorType());
        level = empty;
    }
}

} // namespace

PartitionedScene::PartitionedScene(const World& world, const std::string& path) : mWorld(world), mPath(path)
{
    step(world, [&] {
        auto m = stack::readManifest(path);
        if (!m) throw UsageError(path + ": not a partitioned stack; a render over MPI ranks reads one (exshade-prep "
                                        "--parts K, or under mpirun): render this stack in one process");
        mManifest = std::move(*m);
        const size_t n = mManifest.parts.size(), R = size_t(world.size());
        if (R > n)
            throw UsageError(path + ": " + std::to_string(n) + " part(s) for " + std::to_string(R) +
                             " ranks: a rank renders one part at least, so run at most " + std::to_string(n) + " ranks");
        // the parts must tile a box, as exshade-prep writes them: then every cell outside it that
        // a sample can blend is next to exactly one part's outer face
        CoordBBox all, density, normals;
        using Volume = unsigned __int128; // exact: boxes lie within +-2^30 (stack::partsOf)
        const auto volumeOf = [](const CoordBBox& b) {
            Volume v = 1;
            for (int a = 0; a < 3; ++a) v *= Volume(int64_t(b.max()[a]) - b.min()[a] + 1);
            return v;
        };
        Volume volume = 0;
        for (const auto& p : mManifest.parts) {
            all.expand(p.owned);
            volume += volumeOf(p.owned);
            if (!p.density || !p.normals)
                throw FileError(path, "its parts' active boxes are not recorded (exshade_part_<i>_density_min ...), as "
                                      "exshade-prep records them: re-make the stack with exshade-prep");
            density.expand(*p.density);
            normals.expand(*p.normals);
        }
        if (volume != volumeOf(all))
            throw FileError(path, "its parts do not tile a box, as exshade-prep writes them (a render over MPI ranks "
                                  "needs them to): re-make the stack with exshade-prep");
        if (density.empty()) throw FileError(path, "the density grid has no active voxels");
        for (const auto& p : mManifest.parts) {
            CoordBBox cells = p.owned;
            for (int a = 0; a < 3; ++a) {
                if (p.owned.min()[a] == all.min()[a]) cells.min()[a] -= 1;
                if (p.owned.max()[a] == all.max()[a]) cells.max()[a] += 1;
            }
            mRegions.emplace_back(cells.min().asVec3d(), (cells.max() + Coord(1)).asVec3d());
            mWhole.push_back({cells, density, normals.empty() ? density : normals});
        }
        const size_t r = size_t(world.rank());
        std::vector<render::WholeOf> whole;
        for (size_t i = n * r / R; i < n * (r + 1) / R; ++i) {
            mMine.push_back(i);
            whole.push_back(mWhole[i]);
        }
        mWhole = std::move(whole);
        mStacks.push_back(readPartOn(path, mManifest, mMine.front(), nullptr)); // its metadata and levels for the options
    });
    // every rank's parts on rank 0's transform (a one-process read checks every part against part
    // 0's): its map type and matrix (a stack's transforms are linear, io/vdb_file.h)
    const auto describe = [](const math::Transform& xf) {
        std::ostringstream os;
        os.precision(17);
        os << xf.mapType();
        const Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) os << ' ' << m(r, c);
        return os.str();
    };
    std::string first = world.rank() == 0 ? describe(stack().density->transform()) : std::string();
    world.broadcast(first, 0);
    step(world, [&] {
        if (describe(stack().density->transform()) != first)
            throw FileError(path, "part " + std::to_string(mMine.front()) + " (" + mManifest.parts[mMine.front()].file +
                                      "): its density is not on the transform of part 0's");
    });
}

void PartitionedScene::build(const render::TransferFunction& tf, const render::SceneOptions& options)
{
    step(mWorld, [&] {
        if (!mScenes.empty()) throw Error("internal: PartitionedScene::build twice");
        // one part at a time: its levels are released once its normal pack holds them
        for (size_t k = 0; k < mMine.size(); ++k) {
            if (k > 0) mStacks.push_back(readPartOn(mPath, mManifest, mMine[k], &mStacks.front()->density->transform()));
            mScenes.push_back(std::make_unique<render::Scene>(mStacks[k], tf, options, mWhole[k]));
            releaseLevels(*mStacks[k]);
        }
    });
}

void PartitionedScene::validate(const render::RenderOptions& options)
{
    if (!options.skip) throw UsageError("--no-skip: a render over MPI ranks marches each part's own cells through the skipping walk");
}

render::Camera PartitionedScene::camera(const render::CameraOptions& options) const
{
    if (mScenes.empty()) throw Error("internal: PartitionedScene::camera before build");
    return render::cameraFor(*mScenes.front(), options);
}

image::Image PartitionedScene::render(const render::Camera& camera, const render::RenderOptions& options, int root,
                                      FrameStats* stats) const
{
    render::RenderOptions o = options;
    o.sums = true;
    std::vector<Fragment> fragments;
    FrameStats st;
    int termCount = 0;
    step(mWorld, [&] {
        validate(o);
        if (mScenes.empty()) throw Error("internal: PartitionedScene::render before build");
        image::Image sums;
        for (size_t k = 0; k < mScenes.size(); ++k) {
            render::RenderStats rs;
            render::render(*mScenes[k], camera, o, sums, &rs);
            st.render.samples += rs.samples;
            st.render.shaded += rs.shaded;
            st.render.jumps += rs.jumps;
            st.render.seconds += rs.seconds;
            fragments.push_back(cropFragment(sums, int(mMine[k])));
            o.progress = false; // one bar: the first part's
        }
        termCount = sums.termCount;
    });
    FrameLayout layout;
    layout.width = camera.width();
    layout.height = camera.height();
    layout.termCount = termCount;
    layout.depth = o.depthLayer;
    layout.normal = o.normalLayer;
    layout.camera = &camera;
    layout.transform = &stack().density->transform();
    layout.regions = mRegions;
    image::Image img = composite(mWorld, fragments, layout, root, &st.composite);
    if (stats) *stats = st;
    return img;
}

} // namespace exshade::distributed
