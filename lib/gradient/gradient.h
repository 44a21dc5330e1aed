// exshade/gradient/gradient.h — gradient estimators on sparse float grids.
// Contract: every estimator is a stateless linear stencil, g(x) = sum_k f(x + o_k) c_k, whose
// coefficients c_k are in world units (they honour anisotropic spacing), run in parallel over the
// leaf nodes of the target set with one accessor per thread. The result is a Vec3SGrid named
// "gradient", vector type covariant, with the target set's topology. Where a dataBox is given
// (dense imports), stencil taps outside it are clamped to its edge, so no gradient is invented from
// the background beyond the data. Thread-safe: reads only.
#pragma once
#include <openvdb/openvdb.h>
#include <optional>
#include <string>
#include <vector>

namespace exshade::gradient {

enum class Estimator {
    CD,      ///< central differences, 6 taps (the paper's formula, in world units)
    CD4,     ///< fourth-order central differences, 12 taps, radius 2
    LR4D,    ///< 4D linear regression (Neumann et al. 2000), 26 taps, weights 1/d
    BSPLINE  ///< derivative of the cubic B-spline approximation at the grid points, 18 taps
};

Estimator parseEstimator(const std::string& name); ///< "cd", "cd4", "lr4d", "bspline"; UsageError
std::string estimatorName(Estimator e);
int estimatorRadius(Estimator e);
std::vector<Estimator> allEstimators();

/// One tap of a linear gradient stencil.
struct Tap {
    openvdb::Coord offset;
    openvdb::Vec3d coef;
};
/// The taps of `e` for voxel spacing `spacing` (world units per index step on each axis).
std::vector<Tap> stencil(Estimator e, const openvdb::Vec3d& spacing);

/// The gradient of `density` at the active voxels of `where`.
openvdb::Vec3SGrid::Ptr estimate(const openvdb::FloatGrid& density, const openvdb::MaskGrid& where,
                                 const std::optional<openvdb::CoordBBox>& dataBox, Estimator e);

/// Level 0 of the normal stack: g/|g|, and the zero vector where |g| <= minLength (a plateau has
/// no direction; the shader and the smoothing treat zero normals as "no information").
/// Named "normal_level_0", vector type covariant-normalize.
openvdb::Vec3SGrid::Ptr normalize(const openvdb::Vec3SGrid& gradient, float minLength);

} // namespace exshade::gradient
