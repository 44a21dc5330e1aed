// exshade/stack/smooth.h — the multiscale stack of normal fields.
// Contract: level 0 is given (the normalized gradient); level i+1 is level i filtered with a
// 5-tap-per-axis kernel whose taps sit `stride = 2^i` voxels apart ("a trous"), so every level
// costs the same per voxel whatever its sigma: the effective spatial sigma of level i is
// sigma * sqrt((4^i - 1) / 3) voxels (1, 2.24, 4.58, 9.22, ... for sigma = 1: about doubling per
// level). The filter is masked to the active set (only active neighbours contribute, weights
// renormalized), and neighbours whose normal faces away from the centre's (n . n' <= 0) are
// dropped (Rusinkiewicz's guard for thin sheets). Each level is renormalized; where the weighted
// sum cancels (|sum| < 1e-3 of the total weight) the level keeps level i's normal; zero normals
// (no information) contribute nothing. Never NaN. Thread-safe: reads only its inputs.
#pragma once
#include <openvdb/openvdb.h>
#include <functional>
#include <string>
#include <vector>

namespace exshade::stack {

enum class Filter { Gaussian, Bilateral };
Filter parseFilter(const std::string& name); ///< "gaussian" | "bilateral"; UsageError
std::string filterName(Filter f);

struct SmoothOptions {
    Filter filter = Filter::Bilateral;
    int levels = 4;            ///< normal levels in all, level 0 included
    double sigma = 1.0;        ///< spatial sigma of one kernel application, in strides
    double rangeSigma = 0.5;   ///< bilateral: sigma on |n - n'| (unit normals: 0..2)
    double densitySigma = 0.0; ///< bilateral, joint: sigma on density differences (0: off)
    void validate() const;
};

/// Effective spatial sigma, in voxels, of level `i` (0 for level 0).
double levelSigma(const SmoothOptions& o, int i);
/// Tap stride of the kernel that makes level i+1 from level i.
inline int levelStride(int i) { return 1 << i; }

/// One filter application: `in` smoothed at `stride`. `density` is used by the joint bilateral.
openvdb::Vec3SGrid::Ptr smoothLevel(const openvdb::Vec3SGrid& in, const openvdb::FloatGrid* density,
                                    const SmoothOptions& o, int stride);

/// All levels from level 0 (which is returned first, shared). Named normal_level_i.
/// `onLevel` (optional) is called after each level is made (for a progress bar).
std::vector<openvdb::Vec3SGrid::Ptr> buildLevels(openvdb::Vec3SGrid::Ptr level0,
                                                 const openvdb::FloatGrid* density,
                                                 const SmoothOptions& o,
                                                 const std::function<void()>& onLevel = {});

} // namespace exshade::stack
