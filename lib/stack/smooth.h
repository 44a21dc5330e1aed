// exshade/stack/smooth.h — the multiscale stack of normal fields.
// Contract: level 0 is given (the normalized gradient); level i+1 is level i filtered with a
// 5- or 9-tap-per-axis kernel ("a trous"), so every level costs the same per voxel whatever its sigma.
// Scales are world lengths, so the look does not depend on the sampling: the step from level i to
// i+1 is a Gaussian of world sigma `scale * 2^i`, and level i's effective sigma is
// scale * sqrt((4^i - 1) / 3) (scale, 2.24, 4.58, 9.22 scale, ...: about doubling per level).
// On each axis a of voxel spacing s_a (the transform's axis lengths: anisotropic voxels are
// smoothed isotropically in world space) the kernel's taps sit stride_a = max(1, round(sigma_a))
// voxels apart, with sigma_a = scale * 2^i / s_a voxels, i.e. sigma_a / stride_a strides.
// The filter is masked to the active set (only active neighbours contribute, weights
// renormalized), and neighbours whose normal faces away from the centre's (n . n' <= 0) are
// dropped (Rusinkiewicz's guard for thin sheets). Each level is renormalized; where the weighted
// sum cancels (|sum| < 1e-3 of the total weight) the level keeps level i's normal; zero normals
// (no information) contribute nothing. Never NaN. Thread-safe: reads only its inputs.
// Dense taps (the default, SmoothOptions::denseTaps): where a step's sigma exceeds 1.5 voxels, 9
// taps an axis at half the stride instead (stride max(1, round(sigma / 2)), the same 2 sigma
// reach), which removes most of the sparse comb's departure from a Gaussian.
// `gaussian-direct` is the same cascade with every tap (stride 1, out to 3 sigma, at most the
// active box's extent): cost grows with sigma, and it has none of the sparse taps' departures
// from a Gaussian, which exaggerated shading's gain makes visible as a grid-aligned mottling on
// smooth surfaces (docs/LOOK.md).
#pragma once
#include <openvdb/openvdb.h>
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace exshade::stack {

/// The most normal levels a stack holds (level 0, the gradient, included).
inline constexpr int kMaxLevels = 8;

enum class Filter { Gaussian, Bilateral, GaussianDirect };
Filter parseFilter(const std::string& name); ///< "gaussian" | "bilateral" | "gaussian-direct"; UsageError
std::string filterName(Filter f);
std::string filterNames(); ///< "gaussian|bilateral|gaussian-direct", for --help

struct SmoothOptions {
    Filter filter = Filter::Bilateral;
    int levels = 4;            ///< normal levels in all, level 0 included
    double scale = 0.0;        ///< world sigma of level 1 (0: automatic, defaultScale of the visible set)
    double rangeSigma = 0.5;   ///< bilateral: sigma on |n - n'| (unit normals: 0..2)
    double densitySigma = 0.0; ///< bilateral, joint: sigma on density differences (0: off)
    /// where a step's sigma exceeds 1.5 voxels, its taps: 9 an axis at half the stride (dense, the
    /// default) or the 5 at the stride (sparse; faster, but a grid-aligned mottling on smooth
    /// surfaces under exaggerated shading, docs/LOOK.md)
    bool denseTaps = true;
    void validate() const;
};

/// The automatic scale: 1/256 of the diagonal of the visible set's world bounding box (about 1 mm
/// on the Colin27 brain; docs/LOOK.md), so the levels follow the object's size, not its sampling;
/// at least the smallest voxel spacing (a finer first level would be level 0 again).
double defaultScale(double visibleDiagonal, double minSpacing);

/// Effective world sigma of level `i` (0 for level 0), for a resolved scale (> 0).
double levelSigma(double scale, int i);

/// One kernel application along each axis: the taps' stride in voxels and the sigma in strides.
struct AxisKernel {
    std::array<int, 3> stride{1, 1, 1};
    std::array<double, 3> sigma{1.0, 1.0, 1.0};
};
/// The kernel that makes level i+1 from level i, for voxel spacing `spacing` (world units).
AxisKernel levelKernel(double scale, int i, const openvdb::Vec3d& spacing);

/// How far one filter application with kernel `k` reads from a voxel, in voxels along each index
/// axis (the outermost tap: its half-width in taps times its stride), so a level's value at a voxel
/// depends on the level before only within that box; none for gaussian-direct, whose taps reach to
/// the edge of the active box.
std::optional<std::array<int, 3>> stepReach(const SmoothOptions& o, const AxisKernel& k);
/// One filter application: `in` smoothed by kernel `k`. `density` is used by the joint bilateral.
openvdb::Vec3SGrid::Ptr smoothLevel(const openvdb::Vec3SGrid& in, const openvdb::FloatGrid* density,
                                    const SmoothOptions& o, const AxisKernel& k);

/// All levels from level 0 (which is returned first, shared). Named normal_level_i. `o.scale`
/// must be resolved (> 0); the spacing is level 0's voxel size.
/// `onLevel` (optional) is called after each level is made (for a progress bar).
std::vector<openvdb::Vec3SGrid::Ptr> buildLevels(openvdb::Vec3SGrid::Ptr level0,
                                                 const openvdb::FloatGrid* density,
                                                 const SmoothOptions& o,
                                                 const std::function<void()>& onLevel = {});

} // namespace exshade::stack
