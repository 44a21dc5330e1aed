// exshade/distributed/composite.h — sort-last compositing of the parts' frames over MPI ranks.
// Contract: each rank renders each of its parts as a Scene of the whole (render/scene/scene.h,
// WholeOf) with RenderOptions::sums, so a part's pixel holds the front-to-back sums of the whole's
// lattice points in its cells: premultiplied colour and opacity, the term layers, and the depth and
// normal sums (opacity-weighted, not divided). cropFragment keeps the rectangle of pixels a part
// covers. composite() deals the image's rows to the ranks in bands, sends each band's rectangles
// straight to its rank (direct send: one all-to-all, for any rank count), and there composites each
// pixel's fragments front to back in the order their parts' regions meet the pixel's ray (the
// regions are disjoint boxes, so the order along one ray is the order of the midpoints of the
// intervals it spends in each): C += (1 - A) C_p, A += (1 - A) A_p, and every other sum alike.
// Each band ends its pixels as a one-process frame does (the depth divided by the opacity, the
// normal normalized) and the root gathers the bands. Each local phase ends in distributed::step,
// so a rank that fails stops every rank there. A part's rays terminate on their own (its own opacity),
// so the colour differs from the one-process frame by at most 1 - A for termination opacity A
// (docs/SCALING.md gives the depth's and the normal's bounds); with termination 1 only by float
// rounding.
#pragma once
#include "distributed/world.h"
#include "image/image.h"
#include "render/camera.h"
#include <openvdb/openvdb.h>
#include <cstdint>
#include <vector>

namespace exshade::distributed {

/// One part's frame within the rectangle of pixels it covers.
struct Fragment {
    int part = -1;
    int x0 = 0, y0 = 0; ///< the rectangle's corner; its size is sums' width and height
    image::Image sums;  ///< the rectangle's raw sums (RenderOptions::sums), planes as the frame's
};

/// The fragment of part `part` in its full frame `sums`: the bounding rectangle of its pixels with
/// opacity > 0 (0 x 0 when none).
Fragment cropFragment(const image::Image& sums, int part);

/// The frame being composited: its size and planes, and what orders the parts along each ray.
struct FrameLayout {
    int width = 0, height = 0, termCount = 0;
    bool depth = false, normal = false;
    const render::Camera* camera = nullptr;
    const openvdb::math::Transform* transform = nullptr; ///< the stack's: world to index space
    std::vector<openvdb::BBoxd> regions; ///< each part's cells in continuous index space, by part index
};

struct CompositeStats {
    uint64_t bytesSent = 0;   ///< this rank's, to the other ranks (bands and the gather)
    double exchangeSeconds = 0, compositeSeconds = 0, gatherSeconds = 0;
};

/// The frame of every rank's `mine` at `root` (an empty image elsewhere): a collective.
image::Image composite(const World& world, const std::vector<Fragment>& mine, const FrameLayout& layout, int root,
                       CompositeStats* stats = nullptr);

} // namespace exshade::distributed
