#include "distributed/render.h"
#include "common/error.h"
#include "stack/coarsen.h"
#include <algorithm>
#include <climits>

namespace exshade::distributed {

using namespace openvdb;

namespace {

/// The bounding box of the grid's active values within `box`.
template<typename GridT>
CoordBBox activeBoxWithin(const GridT& grid, const CoordBBox& box)
{
    CoordBBox b;
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        if (it.isVoxelValue()) {
            if (box.isInside(it.getCoord())) b.expand(it.getCoord());
            continue;
        }
        CoordBBox t;
        it.getBoundingBox(t);
        t.intersect(box);
        if (!t.empty()) b.expand(t);
    }
    return b;
}

/// The union of every rank's boxes (empty when all are).
CoordBBox unionOver(const World& world, const CoordBBox& mine)
{
    std::vector<int64_t> v(6, INT64_MAX);
    if (!mine.empty())
        for (int a = 0; a < 3; ++a) {
            v[size_t(a)] = mine.min()[a];
            v[size_t(3 + a)] = -int64_t(mine.max()[a]);
        }
    v = world.minimum(std::move(v));
    if (v[0] == INT64_MAX) return CoordBBox();
    return CoordBBox(Coord(int(v[0]), int(v[1]), int(v[2])), Coord(int(-v[3]), int(-v[4]), int(-v[5])));
}

} // namespace

PartitionedScene::PartitionedScene(const World& world, const std::string& path) : mWorld(world), mPath(path)
{
    CoordBBox density, normals; // this rank's parts' active boxes, within their owned boxes
    step(world, [&] {
        auto m = stack::readManifest(path);
        if (!m) throw UsageError(path + ": not a partitioned stack; a render over MPI ranks reads one (exshade-prep "
                                        "--parts K, or under mpirun): render this stack in one process");
        mManifest = std::move(*m);
        const size_t n = mManifest.parts.size(), R = size_t(world.size());
        if (R > n)
            throw UsageError(path + ": " + std::to_string(n) + " part(s) for " + std::to_string(R) +
                             " ranks: a rank renders one part at least, so run at most " + std::to_string(n) + " ranks");
        // the parts must tile a box (a k-d partition or cubes do): then every cell outside it
        // that a sample can blend is next to exactly one part's outer face
        CoordBBox all;
        uint64_t volume = 0;
        for (const auto& p : mManifest.parts) {
            all.expand(p.owned);
            volume += p.owned.volume();
        }
        if (volume != all.volume())
            throw FileError(path, "its parts do not tile a box, as exshade-prep writes them (a render over MPI ranks "
                                  "needs them to): re-make the stack with exshade-prep");
        for (const auto& p : mManifest.parts) {
            CoordBBox cells = p.owned;
            for (int a = 0; a < 3; ++a) {
                if (p.owned.min()[a] == all.min()[a]) cells.min()[a] -= 1;
                if (p.owned.max()[a] == all.max()[a]) cells.max()[a] += 1;
            }
            mRegions.emplace_back(cells.min().asVec3d(), (cells.max() + Coord(1)).asVec3d());
            mWhole.push_back({cells, {}, {}});
        }
        const size_t r = size_t(world.rank());
        for (size_t i = n * r / R; i < n * (r + 1) / R; ++i) mMine.push_back(i);
        std::vector<render::WholeOf> whole;
        for (const size_t i : mMine) {
            auto s = std::make_shared<stack::Stack>(stack::readPart(path, mManifest, i));
            const std::string where = "part " + std::to_string(i) + " (" + mManifest.parts[i].file + ")";
            if (!mStacks.empty() && s->density->transform() != stack().density->transform())
                throw FileError(path, where + ": its density is not on the transform of part " + std::to_string(mMine[0]) + "'s");
            for (const auto& level : s->levels)
                if (level->transform() != s->density->transform())
                    throw FileError(path, where + ": grid '" + level->getName() +
                                              "' is not on the density's grid (a part holds every grid at one resolution)");
            density.expand(activeBoxWithin(*s->density, mManifest.parts[i].owned));
            if (!s->levels.empty()) normals.expand(activeBoxWithin(*s->levels[0], mManifest.parts[i].owned));
            whole.push_back(mWhole[i]);
            mStacks.push_back(std::move(s));
        }
        mWhole = std::move(whole);
    });
    const CoordBBox d = unionOver(world, density), nb = unionOver(world, normals);
    step(world, [&] {
        if (d.empty()) throw FileError(path, "the density grid has no active voxels");
    });
    for (auto& w : mWhole) {
        w.densityBox = d;
        w.normalBox = nb.empty() ? d : nb;
    }
}

void PartitionedScene::build(const render::TransferFunction& tf, const render::SceneOptions& options)
{
    step(mWorld, [&] {
        mScenes.clear();
        for (size_t k = 0; k < mStacks.size(); ++k)
            mScenes.push_back(std::make_unique<render::Scene>(mStacks[k], tf, options, mWhole[k]));
    });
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
        if (!o.skip) throw UsageError("--no-skip: a render over MPI ranks marches each part's own cells through the skipping walk");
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
