// exshade/distributed/render.h — a partitioned stack rendered over MPI ranks.
// Contract (every member a collective: every rank calls it, in the same order): the ranks split the
// manifest's parts into contiguous runs of its order (a k-d partition's: neighbours in space),
// rank r the parts [n r / R, n (r + 1) / R), so there are at most as many ranks as parts. Each rank
// reads only its parts (stack::readPart: the owned box and its halo) and builds each as a Scene of
// the whole (render/scene/scene.h, WholeOf): its cells are its owned box, grown by one cell where
// the box lies on the outside of the partition (a sample there blends the whole's outermost
// voxels), and the lattice anchor and camera bounds are the whole's, from the parts' active boxes
// the manifest records (stack/parts.h); the parts must tile a box, as exshade-prep writes them. So
// every lattice point of a one-process frame is composited by exactly one part, at the same
// place, with the same values. A frame renders each part's sums and composites them
// (distributed/composite.h) into the image at the root. A failure on any rank (a missing or bad
// part, a usage error) throws the same error on every rank, naming the failing rank.
#pragma once
#include "distributed/composite.h"
#include "distributed/world.h"
#include "render/renderer.h"
#include "stack/parts.h"
#include <memory>
#include <string>
#include <vector>

namespace exshade::distributed {

struct FrameStats {
    render::RenderStats render;   ///< this rank's parts, summed
    CompositeStats composite;     ///< this rank's
};

class PartitionedScene {
public:
    /// Reads the manifest `path` (the whole's boxes are its parts' records) and this rank's first part.
    PartitionedScene(const World& world, const std::string& path);
    /// This rank's first part: the manifest's metadata and the stack's levels.
    const stack::Stack& stack() const { return *mStacks.front(); }
    size_t partCount() const { return mManifest.parts.size(); }
    /// UsageError for options a render over ranks cannot take: `--no-skip` (a part composites
    /// only its own cells, through the skipping walk). render() checks it too.
    static void validate(const render::RenderOptions& options);
    /// Reads this rank's other parts and builds the scenes of all of them, one part at a time, each
    /// part's level grids released once its Scene's normal pack holds them (so build runs once).
    void build(const render::TransferFunction& tf, const render::SceneOptions& options);
    /// The camera of the whole (its world bounds), as a one-process render frames it.
    render::Camera camera(const render::CameraOptions& options) const;
    /// The frame at `root` (an empty image elsewhere): each part's sums, composited (validate()).
    image::Image render(const render::Camera& camera, const render::RenderOptions& options, int root,
                        FrameStats* stats = nullptr) const;

private:
    const World& mWorld;
    std::string mPath;
    stack::Manifest mManifest;
    std::vector<size_t> mMine;
    std::vector<std::shared_ptr<stack::Stack>> mStacks;
    std::vector<render::WholeOf> mWhole; ///< of mine
    std::vector<openvdb::BBoxd> mRegions; ///< every part's cells, continuous index space
    std::vector<std::unique_ptr<render::Scene>> mScenes;
};

} // namespace exshade::distributed
