// exshade/io/slices.h — a dense volume read a few slices at a time, and its grid built from them.
// Contract: the NIfTI and raw readers never hold the file's voxels whole: gridFromSlices reads the
// source twice, slab by slab (kSlab x-y slices, a leaf node's depth), first for the minimum (the
// grid's background) and the NaN/Inf check, then to fill the grid; so an import's memory is the
// grid and one slab. The grid is gridFromDense's of the same values: the same value and the same
// active state at every voxel (voxels equal to the minimum are inactive). Throws FileError naming
// the file for a short or corrupt read and for NaN or Inf voxels, before any grid exists, and
// for a second pass that holds NaN, Inf or values outside the first pass's range (a file
// changed while it was read).
#pragma once
#include "io/volume.h"
#include <openvdb/openvdb.h>
#include <zlib.h>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <type_traits>
#include <string>
#include <vector>

namespace exshade::io {

/// Converts n voxels of type t (host byte order) to float, applying value = raw * slope + inter.
void convertVoxels(RawType t, const void* src, size_t n, float* dst, double slope, double inter);

/// The x-fastest slices of a dense volume, in order, from the first again after each rewind().
class SliceSource {
public:
    virtual ~SliceSource() = default;
    virtual void rewind() = 0;
    /// The next `slices` x-y slices as floats: slices * dims[0] * dims[1] values into `out`.
    virtual void read(int slices, float* out) = 0;
};

/// Slices stored in a file from byte `offset` on, each voxel of `type` (swapped when
/// `swapBytes`), value = raw * slope + inter; read through zlib when `gzip` (a .gz), else as
/// plain bytes (a raw file that happens to begin with gzip's magic stays raw).
class FileSlices final : public SliceSource {
public:
    FileSlices(const std::string& path, bool gzip, uint64_t offset, const std::array<int, 3>& dims, RawType type,
               bool swapBytes, double slope = 1.0, double inter = 0.0);
    FileSlices(const FileSlices&) = delete;
    FileSlices& operator=(const FileSlices&) = delete;
    void rewind() override;
    void read(int slices, float* out) override;

private:
    void readBytes(char* to, size_t n);
    struct CloseGz { void operator()(gzFile f) const { gzclose(f); } };
    struct CloseFile { void operator()(std::FILE* f) const { std::fclose(f); } };
    std::string mPath;
    std::unique_ptr<std::remove_pointer_t<gzFile>, CloseGz> mGz;
    std::unique_ptr<std::FILE, CloseFile> mFile;
    uint64_t mOffset;
    std::array<int, 3> mDims;
    RawType mType;
    bool mSwap;
    double mSlope, mInter;
    std::vector<char> mBytes;
};

/// The range of the finite values among n, and how many are NaN or Inf, added to `from`.
struct ValueRange {
    float lo = INFINITY, hi = -INFINITY;
    size_t nonFinite = 0;
};
ValueRange valueRange(const float* v, size_t n, ValueRange from = {});

constexpr int kSlab = 8; ///< slices a slab: a leaf node's depth, so no leaf spans two slabs

/// The fog-volume grid "density" of the source's dims[0] x dims[1] x dims[2] values (index (0,0,0)
/// the first), with `transform`; `source` names the file in errors.
openvdb::FloatGrid::Ptr gridFromSlices(SliceSource& slices, const std::array<int, 3>& dims,
                                       openvdb::math::Transform::Ptr transform, const std::string& source);

} // namespace exshade::io
