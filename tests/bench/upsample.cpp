// upsample: a volume at twice the resolution along each axis, for the large-case benchmark
// (tests/bench/quarter_mm.sh makes a 0.25 mm Colin27 from the 0.5 mm ch2better with it).
// Reads any input exshade-prep reads (its world frame kept), interpolates each axis in turn with
// the Catmull-Rom cubic (at the midpoints (-a + 9b + 9c - d) / 16, indices clamped at the ends;
// the original samples kept exactly), clamps to the input's value range so that the classifier
// sees the same range, and writes an uncompressed float32 NIfTI-1 whose sform is the input's
// transform at half the spacing: n voxels along an axis become 2n - 1, voxel 2i on input voxel i.
// Usage: upsample INPUT OUTPUT.nii
#include "io/volume.h"
#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <array>
#include <cstdio>
#include <exception>
#include <vector>

using namespace exshade;

namespace {

/// `in` (x fastest, dims d) refined 2x along `axis`: dims d with d[axis] -> 2 d[axis] - 1.
std::vector<float> refineAxis(const std::vector<float>& in, std::array<int64_t, 3>& d, int axis, float lo, float hi)
{
    std::array<int64_t, 3> o = d;
    o[axis] = 2 * d[axis] - 1;
    const int64_t strideIn = axis == 0 ? 1 : axis == 1 ? d[0] : d[0] * d[1];
    const int64_t strideOut = axis == 0 ? 1 : axis == 1 ? o[0] : o[0] * o[1];
    std::vector<float> out(size_t(o[0] * o[1] * o[2]));
    const int64_t n = d[axis];
    // one line along `axis` per (other two coordinates)
    const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;
    tbb::parallel_for(int64_t(0), d[a2], [&](int64_t c2) {
        for (int64_t c1 = 0; c1 < d[a1]; ++c1) {
            std::array<int64_t, 3> p{0, 0, 0};
            p[a1] = c1;
            p[a2] = c2;
            const int64_t baseIn = p[0] + d[0] * (p[1] + d[1] * p[2]);
            const int64_t baseOut = p[0] + o[0] * (p[1] + o[1] * p[2]);
            const auto at = [&](int64_t i) { return in[size_t(baseIn + std::clamp<int64_t>(i, 0, n - 1) * strideIn)]; };
            for (int64_t i = 0; i < n; ++i) {
                out[size_t(baseOut + 2 * i * strideOut)] = at(i);
                if (i + 1 < n) {
                    const float v = (-at(i - 1) + 9.0f * at(i) + 9.0f * at(i + 1) - at(i + 2)) / 16.0f;
                    out[size_t(baseOut + (2 * i + 1) * strideOut)] = std::clamp(v, lo, hi);
                }
            }
        }
    });
    d = o;
    return out;
}

} // namespace

int main(int argc, char** argv)
{
    if (argc != 3) {
        std::fprintf(stderr, "usage: upsample INPUT OUTPUT.nii\n");
        return 2;
    }
    try {
        openvdb::initialize();
        io::Volume v = io::importVolume(argv[1], {});
        if (!v.dataBox) throw std::runtime_error(std::string(argv[1]) + ": not a dense volume");
        const openvdb::CoordBBox box = *v.dataBox;
        std::array<int64_t, 3> d{box.dim()[0], box.dim()[1], box.dim()[2]};
        std::vector<float> values(size_t(d[0] * d[1] * d[2]));
        float lo = INFINITY, hi = -INFINITY;
        {
            auto acc = v.density->getConstAccessor();
            size_t n = 0;
            for (int k = box.min()[2]; k <= box.max()[2]; ++k)
                for (int j = box.min()[1]; j <= box.max()[1]; ++j)
                    for (int i = box.min()[0]; i <= box.max()[0]; ++i) {
                        const float x = acc.getValue(openvdb::Coord(i, j, k));
                        values[n++] = x;
                        lo = std::min(lo, x);
                        hi = std::max(hi, x);
                    }
        }
        const openvdb::math::Transform::Ptr xform = v.density->transform().copy();
        xform->preTranslate(openvdb::Vec3d(box.min().asVec3d())); // voxel 0 of the output on the box's first voxel
        v.density.reset();
        for (int axis = 0; axis < 3; ++axis) values = refineAxis(values, d, axis, lo, hi);
        xform->preScale(0.5);
        auto grid = openvdb::FloatGrid::create(0.0f);
        grid->setTransform(xform);
        const openvdb::CoordBBox out(openvdb::Coord(0), openvdb::Coord(int(d[0] - 1), int(d[1] - 1), int(d[2] - 1)));
        {
            openvdb::tools::Dense<float, openvdb::tools::LayoutXYZ> dense(out, values.data());
            openvdb::tools::copyFromDense(dense, *grid, 0.0f);
        }
        values = {};
        io::DenseWriteOptions wo;
        wo.oriented = true;
        io::writeDense(argv[2], *grid, out, "nii", wo);
        std::printf("%s: %lld x %lld x %lld voxels of %g mm\n", argv[2], (long long)d[0], (long long)d[1], (long long)d[2],
                    grid->voxelSize()[0]);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "upsample: %s\n", e.what());
        return 1;
    }
}
