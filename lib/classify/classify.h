// exshade/classify/classify.h — which voxels can be seen, and which must be stored for them.
// Contract: visible V = active voxels whose value lies in [lo, hi]; the normal set N = V dilated by
// one voxel (26-neighbourhood: everything a trilinear sample touching V reads); the stored density
// D = N dilated by the estimator's radius, filled with the source's own values, so every gradient
// stencil centred in N reads real data. For dense inputs all sets are clipped to the data box.
// Everything outside D is inactive background and costs neither memory nor time.
#pragma once
#include "io/volume.h"
#include <openvdb/openvdb.h>
#include <optional>

namespace exshade::classify {

struct Options {
    std::optional<double> threshold;              ///< visible: value >= T
    std::optional<std::array<double, 2>> range;   ///< visible: LO <= value <= HI
    int estimatorRadius = 1;                      ///< stencil radius of the gradient estimator
};

/// Value statistics that the renderer's presets and exshade-inspect use.
struct ValueStats {
    double min = 0, max = 0;      ///< over the data (dense box, or the active values of a .vdb)
    double otsu = 0;              ///< Otsu's threshold over the same values
    double p01 = 0, p50 = 0, p99 = 0; ///< percentiles of the visible values
};

/// The choices made over the whole volume: the visible range and its rule, the statistics, and
/// how many voxels are visible and their index bounding box.
struct Choice {
    double lo = 0, hi = 0;        ///< the visible value range used
    std::string rule;             ///< how it was chosen, e.g. "default: halfway from min to Otsu"
    ValueStats stats;
    uint64_t visibleCount = 0;
    openvdb::CoordBBox visibleBox; ///< V's index bounding box
};
/// The global choices (the FileError of an empty visible set or a visible background without a
/// data box included). Default threshold: see classify().
Choice choose(const io::Volume& volume, const Options& options);

/// V, N and D (with the source's values) for the range of `choice`, computed from the source's
/// voxels within `region` only (the whole volume when empty): V is then right on region, N one
/// voxel inside its faces, D 1 + max(1, estimatorRadius) voxels inside (the data box's faces are the
/// volume's own and clip as in the whole). The unit a brick of a bounded or distributed prep runs.
struct Sets {
    openvdb::MaskGrid::Ptr visible;  ///< V
    openvdb::MaskGrid::Ptr normals;  ///< N = V (+) 1
    openvdb::FloatGrid::Ptr density; ///< values on D, class fog volume, named "density"
};
Sets sets(const io::Volume& volume, const Choice& choice, int estimatorRadius,
          const std::optional<openvdb::CoordBBox>& region = std::nullopt);
/// A classification: the choices and the sets they give (Result{choice, sets}).
struct Result : Choice, Sets {};

/// Default threshold: halfway between the data minimum (the background: air, or an MRI's zero)
/// and Otsu's threshold, so the faint partial-volume rim of a surface stays visible while the
/// noise floor of the background does not.
Result classify(const io::Volume& volume, const Options& options);

} // namespace exshade::classify
