#include "io/slices.h"
#include "common/error.h"
#include <openvdb/tools/Dense.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

namespace exshade::io {

FileSlices::FileSlices(const std::string& path, bool gzip, uint64_t offset, const std::array<int, 3>& dims, RawType type,
                       bool swapBytes, double slope, double inter)
    : mPath(path), mOffset(offset), mDims(dims), mType(type), mSwap(swapBytes && rawTypeSize(type) > 1), mSlope(slope),
      mInter(inter)
{
    if (gzip) {
        mGz.reset(gzopen(path.c_str(), "rb"));
        if (mGz) gzbuffer(mGz.get(), 1u << 17);
    } else {
        mFile.reset(std::fopen(path.c_str(), "rb"));
    }
    if (!mGz && !mFile) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
    rewind();
}

void FileSlices::rewind()
{
    if (mOffset > uint64_t(std::numeric_limits<long>::max())) throw FileError(mPath, "data offset out of range");
    const bool ok = mGz ? gzrewind(mGz.get()) == 0 && gzseek(mGz.get(), z_off_t(mOffset), SEEK_SET) == z_off_t(mOffset)
                        : std::fseek(mFile.get(), long(mOffset), SEEK_SET) == 0;
    if (!ok) throw FileError(mPath, "cannot seek to the voxel data (byte " + std::to_string(mOffset) + ")");
}

void FileSlices::readBytes(char* to, size_t n)
{
    size_t got = 0;
    while (got < n) {
        const unsigned chunk = unsigned(std::min<size_t>(n - got, size_t(1) << 30));
        long r = 0;
        if (mGz) {
            r = gzread(mGz.get(), to + got, chunk);
            if (r < 0) {
                int zerr = Z_OK;
                const char* msg = gzerror(mGz.get(), &zerr);
                throw FileError(mPath, std::string("truncated or corrupt gzip data: ") + (msg ? msg : "unknown error"));
            }
        } else {
            r = long(std::fread(to + got, 1, chunk, mFile.get()));
            if (r == 0 && std::ferror(mFile.get())) throw FileError(mPath, std::string("read failed: ") + std::strerror(errno));
        }
        if (r == 0) {
            std::ostringstream os;
            os << "truncated: the voxel data ends early (" << mDims[0] << "x" << mDims[1] << "x" << mDims[2] << " voxels of "
               << rawTypeSize(mType) << " byte(s) from byte " << mOffset << ")";
            throw FileError(mPath, os.str());
        }
        got += size_t(r);
    }
}

void FileSlices::read(int slices, float* out)
{
    const size_t n = size_t(mDims[0]) * size_t(mDims[1]) * size_t(slices), esize = rawTypeSize(mType);
    mBytes.resize(n * esize);
    readBytes(mBytes.data(), mBytes.size());
    if (mSwap)
        for (size_t i = 0; i < n; ++i) std::reverse(mBytes.begin() + i * esize, mBytes.begin() + (i + 1) * esize);
    convertVoxels(mType, mBytes.data(), n, out, mSlope, mInter);
}

ValueRange valueRange(const float* v, size_t n, ValueRange from)
{
    return tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, n, 1 << 16), from,
        [&](const tbb::blocked_range<size_t>& r, ValueRange a) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                if (!std::isfinite(v[i])) {
                    ++a.nonFinite;
                    continue;
                }
                a.lo = std::min(a.lo, v[i]);
                a.hi = std::max(a.hi, v[i]);
            }
            return a;
        },
        [](ValueRange a, const ValueRange& b) {
            a.lo = std::min(a.lo, b.lo);
            a.hi = std::max(a.hi, b.hi);
            a.nonFinite += b.nonFinite;
            return a;
        });
}

openvdb::FloatGrid::Ptr gridFromSlices(SliceSource& slices, const std::array<int, 3>& dims,
                                       openvdb::math::Transform::Ptr transform, const std::string& source)
{
    const size_t slice = size_t(dims[0]) * size_t(dims[1]);
    std::vector<float> slab(slice * size_t(std::min(kSlab, dims[2])));
    // 1. the minimum (the background) and the check for NaN and Inf
    ValueRange mm;
    slices.rewind();
    for (int z = 0; z < dims[2]; z += kSlab) {
        const int n = std::min(kSlab, dims[2] - z);
        slices.read(n, slab.data());
        mm = valueRange(slab.data(), slice * size_t(n), mm);
    }
    if (mm.nonFinite) {
        std::ostringstream os;
        os << mm.nonFinite << " voxel(s) are NaN or Inf; exshade needs finite values";
        throw FileError(source, os.str());
    }
    // 2. the grid, a slab at a time (each slab's leaves are its own)
    auto grid = openvdb::FloatGrid::create(mm.lo);
    slices.rewind();
    for (int z = 0; z < dims[2]; z += kSlab) {
        const int n = std::min(kSlab, dims[2] - z);
        slices.read(n, slab.data());
        const ValueRange again = valueRange(slab.data(), slice * size_t(n));
        if (again.nonFinite || again.lo < mm.lo || again.hi > mm.hi) throw FileError(source, "changed while it was read");
        const openvdb::CoordBBox box(openvdb::Coord(0, 0, z), openvdb::Coord(dims[0] - 1, dims[1] - 1, z + n - 1));
        openvdb::tools::Dense<const float, openvdb::tools::LayoutXYZ> dense(box, slab.data());
        openvdb::tools::copyFromDense(dense, *grid, /*tolerance=*/0.0f);
    }
    grid->setTransform(transform);
    grid->setName("density");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    return grid;
}

} // namespace exshade::io
