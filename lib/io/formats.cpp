// NIfTI-1 (libnifti2's niftiio), NRRD (teem) and raw readers. NIfTI and raw are read a slab at a
// time (io/slices.h); NRRD, which teem loads whole, fills a dense float array for gridFromDense.
#include "io/volume.h"
#include "common/error.h"
#include "io/frame.h"
#include "io/slices.h"
#include "io/vdb_file.h"
#include <nifti1_io.h>
#include <teem/nrrd.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <memory>
#include <optional>
#include <sstream>
#include <sys/stat.h>
#include <vector>
#include <zlib.h>

namespace exshade::io {

namespace {

template<typename T>
void convert(const void* src, size_t n, float* dst, double slope, double inter)
{
    const T* s = static_cast<const T*>(src);
    if (slope == 1.0 && inter == 0.0)
        for (size_t i = 0; i < n; ++i) dst[i] = float(s[i]);
    else
        for (size_t i = 0; i < n; ++i) dst[i] = float(double(s[i]) * slope + inter);
}

} // namespace

void convertVoxels(RawType t, const void* src, size_t n, float* dst, double slope, double inter)
{
    switch (t) {
    case RawType::U8: convert<uint8_t>(src, n, dst, slope, inter); break;
    case RawType::I8: convert<int8_t>(src, n, dst, slope, inter); break;
    case RawType::U16: convert<uint16_t>(src, n, dst, slope, inter); break;
    case RawType::I16: convert<int16_t>(src, n, dst, slope, inter); break;
    case RawType::U32: convert<uint32_t>(src, n, dst, slope, inter); break;
    case RawType::I32: convert<int32_t>(src, n, dst, slope, inter); break;
    case RawType::U64: convert<uint64_t>(src, n, dst, slope, inter); break;
    case RawType::I64: convert<int64_t>(src, n, dst, slope, inter); break;
    case RawType::F32: convert<float>(src, n, dst, slope, inter); break;
    case RawType::F64: convert<double>(src, n, dst, slope, inter); break;
    }
}

namespace {

std::optional<RawType> niftiType(int dt)
{
    switch (dt) {
    case DT_UINT8: return RawType::U8;
    case DT_INT8: return RawType::I8;
    case DT_UINT16: return RawType::U16;
    case DT_INT16: return RawType::I16;
    case DT_UINT32: return RawType::U32;
    case DT_INT32: return RawType::I32;
    case DT_UINT64: return RawType::U64;
    case DT_INT64: return RawType::I64;
    case DT_FLOAT32: return RawType::F32;
    case DT_FLOAT64: return RawType::F64;
    default: return std::nullopt;
    }
}

std::optional<RawType> nrrdType(int t)
{
    switch (t) {
    case nrrdTypeUChar: return RawType::U8;
    case nrrdTypeChar: return RawType::I8;
    case nrrdTypeUShort: return RawType::U16;
    case nrrdTypeShort: return RawType::I16;
    case nrrdTypeUInt: return RawType::U32;
    case nrrdTypeInt: return RawType::I32;
    case nrrdTypeULLong: return RawType::U64;
    case nrrdTypeLLong: return RawType::I64;
    case nrrdTypeFloat: return RawType::F32;
    case nrrdTypeDouble: return RawType::F64;
    default: return std::nullopt;
    }
}

/// Dimensions in range, and the import's memory within io::memoryLimitBytes(), checked before any
/// allocation: the grid at full occupancy, and the file's voxels of `voxelBytes` with their float
/// copy, whole or (`streamed`: io/slices.h) a slab of them.
void checkDims(const std::string& path, const std::array<int, 3>& dims, size_t voxelBytes, bool streamed = false)
{
    for (int d : dims)
        if (d < 1 || d > 65536)
            throw FileError(path, "dimension " + std::to_string(d) + " is out of range [1, 65536]");
    const double n = double(dims[0]) * dims[1] * dims[2];
    if (n > 4.0e9)
        throw FileError(path, "volume of " + std::to_string(size_t(n)) + " voxels is too large (limit 4e9)");
    const double held = streamed ? double(dims[0]) * dims[1] * std::min(dims[2], kSlab) : n;
    const double need = n * 4.5 + held * (double(voxelBytes) + 4.0), limit = double(memoryLimitBytes());
    if (need > limit) {
        std::ostringstream os;
        os << "a " << dims[0] << "x" << dims[1] << "x" << dims[2] << " volume needs about " << std::fixed
           << std::setprecision(0) << need / 1048576.0 << " MiB of memory to import, more than the "
           << limit / 1048576.0 << " MiB limit (physical memory, or EXSHADE_MEMORY_LIMIT_MB)";
        throw FileError(path, os.str());
    }
}

std::string oneLine(std::string s)
{
    for (char& c : s)
        if (c == '\n' || c == '\t') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    const auto first = s.find_first_not_of(' ');
    return first == std::string::npos ? "" : s.substr(first);
}

bool fileReadable(const std::string& path)
{
    struct stat st;
    return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

/// Fills `v` with the grid of a dense x-fastest volume (world by `m`, named in errors as
/// v.frameSource), its data box, and the path and format it came from.
void setDenseVolume(Volume& v, const std::vector<float>& values, const std::array<int, 3>& dims,
                    const double m[3][4], const std::string& path, const char* format)
{
    v.density = gridFromDense(values.data(), dims, affineTransform(m, path, "the " + v.frameSource), path);
    v.dataBox = openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(dims[0] - 1, dims[1] - 1, dims[2] - 1));
    v.source = path;
    v.format = format;
}

} // namespace

namespace {

using NiftiImage = std::unique_ptr<nifti_image, void (*)(nifti_image*)>;

/// The header's dimensions: a 3D scalar volume whose import checkDims accepts.
std::array<int, 3> niftiShape(const std::string& path, const nifti_image& nim)
{
    if (nim.nx < 1 || nim.ny < 1 || nim.nz < 1 ||
        (nim.ndim > 3 && (nim.nt > 1 || nim.nu > 1 || nim.nv > 1 || nim.nw > 1)))
        throw FileError(path, "is not a 3D scalar volume (dim " + std::to_string(nim.ndim) + ", " +
                                  std::to_string(nim.nx) + "x" + std::to_string(nim.ny) + "x" +
                                  std::to_string(nim.nz) + "x" + std::to_string(nim.nt) + ")");
    const std::array<int, 3> dims{int(nim.nx), int(nim.ny), int(nim.nz)};
    checkDims(path, dims, size_t(std::max(1, nim.nbyper)), true);
    return dims;
}

/// The image data file (this file, or the .img of a two-file pair or ANALYZE header), whether it
/// is gzip-compressed, and the slope and intercept of its values (unscaled when the slope is zero
/// or not finite; no intercept when it is not finite). An uncompressed file must hold all its
/// voxels (a compressed one that ends early fails as it is read).
struct NiftiData {
    std::string file;
    bool gzip = false;
    uint64_t offset = 0; ///< of the first voxel in `file`
    double slope = 1.0, inter = 0.0;
};
NiftiData niftiData(const std::string& path, const nifti_image& nim)
{
    NiftiData d;
    d.file = nim.iname ? std::string(nim.iname) : path;
    d.gzip = d.file.size() > 3 && d.file.compare(d.file.size() - 3, 3, ".gz") == 0;
    const std::string which = d.file == path ? "" : "its image file " + d.file + " ";
    const double bytes = double(nim.nvox) * nim.nbyper;
    if (nim.iname_offset < 0 && d.gzip) // ANALYZE's "the data ends the file" cannot be found in a stream
        throw FileError(path, "a negative vox_offset in a compressed file");
    if (!d.gzip) {
        const double have = double(nifti_get_filesize(d.file.c_str()));
        const double need = (nim.iname_offset < 0 ? 0.0 : double(nim.iname_offset)) + bytes;
        if (have < need)
            throw FileError(path, "truncated: " + which + "holds " + std::to_string(size_t(std::max(0.0, have))) +
                                      " bytes, the header needs " + std::to_string(size_t(need)));
        // a negative offset: the voxels are the file's last bytes (niftiio's reading of it)
        d.offset = nim.iname_offset < 0 ? uint64_t(have - bytes) : uint64_t(nim.iname_offset);
    } else {
        d.offset = uint64_t(nim.iname_offset);
    }
    d.slope = nim.scl_slope;
    d.inter = nim.scl_inter;
    if (!(std::isfinite(d.slope) && d.slope != 0.0)) { d.slope = 1.0; d.inter = 0.0; }
    if (!std::isfinite(d.inter)) d.inter = 0.0;
    return d;
}

/// The index-to-world matrix `m`, and v's frame, frameSource and up. World = NIfTI's scanner
/// space, RAS+ millimetres: the sform when sform_code > 0, else the qform when qform_code > 0
/// (NIfTI-1 methods 3 and 2); else pixdim scaling (method 1, which the standard keeps for
/// ANALYZE compatibility and gives no anatomical meaning).
void niftiWorld(const std::string& path, const nifti_image& nim, double m[3][4], Volume& v)
{
    if (nim.sform_code > 0 || nim.qform_code > 0) {
        const bool sform = nim.sform_code > 0;
        const mat44& a = sform ? nim.sto_xyz : nim.qto_xyz;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) {
                m[r][c] = double(a.m[r][c]);
                if (!std::isfinite(m[r][c]))
                    throw FileError(path, std::string("the ") + (sform ? "sform" : "qform") +
                                              " holds a non-finite value");
            }
        v.frame = Frame::RAS;
        v.frameSource = sform ? "sform" : "qform";
        v.up = {0.0, 0.0, 1.0};
    } else {
        const double d[3] = {nim.dx, nim.dy, nim.dz};
        for (int a = 0; a < 3; ++a) m[a][a] = (std::isfinite(d[a]) && d[a] != 0.0) ? std::fabs(d[a]) : 1.0;
        v.frame = Frame::None;
        v.frameSource = "pixdim";
        v.up = {0.0, 0.0, 1.0}; // ANALYZE's usual axial order: k toward the top of the head
    }
}

} // namespace

Volume readNifti(const std::string& path)
{
    if (!fileReadable(path)) throw FileError(path, "cannot open (no such file)");
    nifti_set_debug_level(0);
    NiftiImage nim(nifti_image_read(path.c_str(), 0), nifti_image_free);
    if (!nim) throw FileError(path, "not a readable NIfTI-1 file (bad or missing header)");
    const std::array<int, 3> dims = niftiShape(path, *nim);
    const auto type = niftiType(nim->datatype);
    if (!type)
        throw FileError(path, std::string("unsupported NIfTI voxel type ") + nifti_datatype_string(nim->datatype));
    const NiftiData data = niftiData(path, *nim);
    double m[3][4] = {{0}};
    Volume v;
    niftiWorld(path, *nim, m, v);
    FileSlices slices(data.file, data.gzip, data.offset, dims, *type,
                      nim->byteorder != nifti_short_order(), data.slope, data.inter);
    nim.reset();
    v.density = gridFromSlices(slices, dims, affineTransform(m, path, "the " + v.frameSource), path);
    v.dataBox = openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(dims[0] - 1, dims[1] - 1, dims[2] - 1));
    v.source = path;
    v.format = "nifti";
    return v;
}

namespace {

using NrrdPtr = std::unique_ptr<Nrrd, Nrrd* (*)(Nrrd*)>;

/// The FileError for a failed nrrdLoad, with teem's reason.
FileError nrrdError(const std::string& path)
{
    char* err = biffGetDone(NRRD);
    std::string msg = err ? oneLine(err) : "unknown error";
    free(err);
    // teem's messages are a chain "[nrrd] fn: what"; keep the last, innermost reason.
    const auto pos = msg.rfind("[nrrd]");
    if (pos != std::string::npos && pos > 0) msg = oneLine(msg.substr(pos + 6));
    return FileError(path, "not a readable NRRD file: " + msg);
}

/// The dimensions of a 3D scalar NRRD, each in range and the whole import within checkDims.
std::array<int, 3> nrrdShape(const std::string& path, const Nrrd& n)
{
    if (n.dim != 3)
        throw FileError(path, "is not a 3D scalar volume (NRRD dimension " + std::to_string(n.dim) + ")");
    for (unsigned a = 0; a < 3; ++a)
        if (n.axis[a].size < 1 || n.axis[a].size > 65536)
            throw FileError(path, "dimension " + std::to_string(n.axis[a].size) + " is out of range [1, 65536]");
    const std::array<int, 3> d{int(n.axis[0].size), int(n.axis[1].size), int(n.axis[2].size)};
    const size_t esize = n.type > nrrdTypeUnknown && n.type < nrrdTypeBlock ? nrrdTypeSize[n.type] : 1;
    checkDims(path, d, esize);
    return d;
}

/// Reads the header alone, before the volume (teem allocates the whole volume before reading it):
/// its dimensions must fit the memory limit, and a detached header's data files must be regular
/// files (not a device or a pipe that never ends).
void checkNrrdHeader(const std::string& path)
{
    NrrdPtr header(nrrdNew(), nrrdNuke);
    std::unique_ptr<NrrdIoState, NrrdIoState* (*)(NrrdIoState*)> nio(nrrdIoStateNew(), nrrdIoStateNix);
    nio->skipData = AIR_TRUE;
    if (nrrdLoad(header.get(), path.c_str(), nio.get())) throw nrrdError(path);
    nrrdShape(path, *header);
    const std::string dir = path.find('/') == std::string::npos ? "." : path.substr(0, path.rfind('/'));
    for (unsigned i = 0; nio->dataFNArr && i < nio->dataFNArr->len; ++i) {
        const std::string name = nio->dataFN[i] ? nio->dataFN[i] : "";
        const std::string full = !name.empty() && name[0] == '/' ? name : dir + "/" + name;
        if (!fileReadable(full))
            throw FileError(path, "names data file '" + name.substr(0, 200) + "', which is not a regular file");
    }
}

/// The loaded samples as floats (NRRD has no value scaling).
std::vector<float> nrrdValues(const std::string& path, const Nrrd& nrrd, const std::array<int, 3>& dims)
{
    const size_t n = size_t(dims[0]) * dims[1] * dims[2];
    std::vector<float> values(n);
    const auto type = nrrdType(nrrd.type);
    if (!type) throw FileError(path, "unsupported NRRD type " + std::to_string(nrrd.type));
    convertVoxels(*type, nrrd.data, n, values.data(), 1.0, 0.0);
    return values;
}

/// The signs that take an anatomical space's axes to RAS+ (LPS and LAS negate the axes that
/// point the other way); other spaces keep the file's axes.
std::array<double, 3> rasFlip(int space)
{
    switch (space) {
    case nrrdSpaceRightAnteriorSuperior: case nrrdSpaceRightAnteriorSuperiorTime: return {1.0, 1.0, 1.0};
    case nrrdSpaceLeftAnteriorSuperior: case nrrdSpaceLeftAnteriorSuperiorTime: return {-1.0, 1.0, 1.0};
    case nrrdSpaceLeftPosteriorSuperior: case nrrdSpaceLeftPosteriorSuperiorTime: return {-1.0, -1.0, 1.0};
    default: return {1.0, 1.0, 1.0}; // scanner-xyz, 3D-right-handed, ...: the file's axes, no anatomy
    }
}

/// The index-to-world matrix `m`, and v's frame, frameSource and up. World: `space directions`
/// and `space origin` (the centre of the first sample) when the file has a space; anatomical
/// spaces are converted to RAS+. Without a space: per-axis spacings (1 where none is given).
void nrrdWorld(const std::string& path, const Nrrd& nrrd, double m[3][4], Volume& v)
{
    const int space = nrrd.space;
    if (nrrd.spaceDim > 0) {
        if (nrrd.spaceDim != 3)
            throw FileError(path, "has a " + std::to_string(nrrd.spaceDim) +
                                      "-dimensional space; exshade reads 3D spaces");
        const std::array<double, 3> flip = rasFlip(space);
        const bool anatomical = space >= nrrdSpaceRightAnteriorSuperior && space <= nrrdSpaceLeftPosteriorSuperiorTime;
        for (int a = 0; a < 3; ++a) {
            for (int r = 0; r < 3; ++r) {
                const double d = nrrd.axis[a].spaceDirection[r];
                if (!std::isfinite(d))
                    throw FileError(path, "axis " + std::to_string(a) + " has no (or a non-finite) space direction");
                m[r][a] = flip[r] * d;
            }
        }
        for (int r = 0; r < 3; ++r) {
            const double o = nrrd.spaceOrigin[r];
            m[r][3] = std::isfinite(o) ? flip[r] * o : 0.0;
        }
        v.frame = anatomical ? Frame::RAS : Frame::None;
        v.frameSource =
            std::string("space directions (") + airEnumStr(nrrdSpace, space) + (anatomical ? " -> RAS)" : ")");
        v.up = anatomical ? std::array<double, 3>{0.0, 0.0, 1.0} : std::array<double, 3>{0.0, 1.0, 0.0};
    } else {
        for (unsigned a = 0; a < 3; ++a) {
            const double s = nrrd.axis[a].spacing;
            m[a][a] = (std::isfinite(s) && s != 0.0) ? std::fabs(s) : 1.0;
        }
        v.frame = Frame::None;
        v.frameSource = "spacings";
    }
}

} // namespace

Volume readNrrd(const std::string& path)
{
    if (!fileReadable(path)) throw FileError(path, "cannot open (no such file)");
    checkNrrdHeader(path);
    NrrdPtr nrrd(nrrdNew(), nrrdNuke);
    if (nrrdLoad(nrrd.get(), path.c_str(), nullptr)) throw nrrdError(path);
    const std::array<int, 3> dims = nrrdShape(path, *nrrd);
    const std::vector<float> values = nrrdValues(path, *nrrd, dims);
    Volume v;
    double m[3][4] = {{0}};
    nrrdWorld(path, *nrrd, m, v);
    setDenseVolume(v, values, dims, m, path, "nrrd");
    return v;
}

Volume readRaw(const std::string& path, const ImportOptions& options)
{
    const auto dims = *options.dims;
    checkDims(path, dims, rawTypeSize(options.type.value_or(ImportOptions::kRawType)), true);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
    in.seekg(0, std::ios::end);
    const uint64_t fileSize = uint64_t(in.tellg());
    const size_t n = size_t(dims[0]) * dims[1] * dims[2];
    const RawType type = options.type.value_or(ImportOptions::kRawType);
    const uint64_t offset = options.offset.value_or(ImportOptions::kRawOffset);
    const bool bigEndian = options.bigEndian.value_or(ImportOptions::kRawBigEndian);
    const size_t esize = rawTypeSize(type);
    const uint64_t need = offset + uint64_t(n) * esize;
    if (fileSize != need) {
        std::ostringstream os;
        os << "file is " << fileSize << " bytes, but --offset " << offset << " + dims "
           << dims[0] << "x" << dims[1] << "x" << dims[2] << " x " << esize << " byte(s) needs " << need;
        throw FileError(path, os.str());
    }
    in.close();
    const bool hostBig = [] { const uint16_t x = 1; return *reinterpret_cast<const uint8_t*>(&x) == 0; }();
    FileSlices slices(path, false, offset, dims, type, bigEndian != hostBig);
    Volume v;
    v.density = gridFromSlices(slices, dims, spacingTransform(options.spacing[0], options.spacing[1], options.spacing[2], path), path);
    v.dataBox = openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(dims[0] - 1, dims[1] - 1, dims[2] - 1));
    v.source = path;
    v.format = "raw";
    v.frameSource = "spacing";
    if (options.up) {
        const auto& u = *options.up;
        const double len = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        if (!(len > 0.0 && std::isfinite(len))) throw UsageError("--up must be a non-zero, finite vector");
        v.up = {u[0] / len, u[1] / len, u[2] / len};
    }
    return v;
}

namespace {

/// The grid's values over `box`, x fastest.
std::vector<float> denseValues(const openvdb::FloatGrid& grid, const openvdb::CoordBBox& box)
{
    const auto dim = box.dim();
    std::vector<float> values(size_t(dim[0]) * dim[1] * dim[2]);
    auto acc = grid.getConstAccessor();
    size_t n = 0;
    for (int k = box.min()[2]; k <= box.max()[2]; ++k)
        for (int j = box.min()[1]; j <= box.max()[1]; ++j)
            for (int i = box.min()[0]; i <= box.max()[0]; ++i) values[n++] = acc.getValue(openvdb::Coord(i, j, k));
    return values;
}

/// The values as raw float32 (host byte order, no header).
void writeRawDense(const std::string& path, const std::vector<float>& values)
{
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * sizeof(float)));
    if (!out) throw FileError(path, "cannot write");
}

/// The matrix `m` as the header's orientation: a qform (scanner) when `qform`, else an sform.
void setNiftiOrientation(nifti_image* nim, const double m[3][4], bool qform)
{
    mat44 a;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) a.m[r][c] = r < 3 ? float(m[r][c]) : (c == 3 ? 1.0f : 0.0f);
    if (qform) {
        float qb, qc, qd, qx, qy, qz, dx, dy, dz, qfac;
        nifti_mat44_to_quatern(a, &qb, &qc, &qd, &qx, &qy, &qz, &dx, &dy, &dz, &qfac);
        nim->qform_code = NIFTI_XFORM_SCANNER_ANAT;
        nim->quatern_b = qb; nim->quatern_c = qc; nim->quatern_d = qd;
        nim->qoffset_x = qx; nim->qoffset_y = qy; nim->qoffset_z = qz;
        nim->qfac = qfac;
        nim->dx = nim->pixdim[1] = dx;
        nim->dy = nim->pixdim[2] = dy;
        nim->dz = nim->pixdim[3] = dz;
        nim->pixdim[0] = qfac;
        nim->qto_xyz = nifti_quatern_to_mat44(qb, qc, qd, qx, qy, qz, dx, dy, dz, qfac);
        nim->sform_code = 0;
    } else {
        nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
        nim->sto_xyz = a;
        nim->qform_code = 0;
    }
}

/// The values as a float32 NIfTI-1 file (gzip when the path ends in .gz).
void writeNiftiDense(const std::string& path, std::vector<float>& values, const openvdb::Coord& dim,
                     const openvdb::Vec3d& vs, const double m[3][4], const DenseWriteOptions& wo)
{
    const int dims[8] = {3, dim[0], dim[1], dim[2], 1, 1, 1, 1};
    nifti_image* nim = nifti_make_new_nim(dims, DT_FLOAT32, 0);
    if (!nim) throw FileError(path, "cannot make a NIfTI header");
    nim->dx = nim->pixdim[1] = float(vs[0]);
    nim->dy = nim->pixdim[2] = float(vs[1]);
    nim->dz = nim->pixdim[3] = float(vs[2]);
    if (wo.oriented) setNiftiOrientation(nim, m, wo.qform);
    nim->data = values.data();
    if (nifti_set_filenames(nim, path.c_str(), 0, 1) != 0) {
        nim->data = nullptr;
        nifti_image_free(nim);
        throw FileError(path, "not a NIfTI file name");
    }
    nifti_image_write(nim);
    nim->data = nullptr;
    nifti_image_free(nim);
    if (!fileReadable(path)) throw FileError(path, "cannot write");
}

/// The values as a gzip-encoded float NRRD.
void writeNrrdDense(const std::string& path, std::vector<float>& values, const openvdb::Coord& dim,
                    const openvdb::Vec3d& vs, const double m[3][4], const DenseWriteOptions& wo)
{
    std::unique_ptr<Nrrd, Nrrd* (*)(Nrrd*)> nrrd(nrrdNew(), nrrdNix);
    if (nrrdWrap_va(nrrd.get(), values.data(), nrrdTypeFloat, 3, size_t(dim[0]), size_t(dim[1]), size_t(dim[2])))
        throw FileError(path, "cannot wrap data as NRRD");
    if (wo.oriented) {
        if (wo.nrrdSpace != "RAS" && wo.nrrdSpace != "LPS")
            throw UsageError("writeDense: NRRD space must be RAS or LPS, not '" + wo.nrrdSpace + "'");
        const double f = wo.nrrdSpace == "LPS" ? -1.0 : 1.0; // LPS negates x and y of RAS
        nrrdSpaceSet(nrrd.get(), f < 0 ? nrrdSpaceLeftPosteriorSuperior : nrrdSpaceRightAnteriorSuperior);
        double d[3][NRRD_SPACE_DIM_MAX], origin[NRRD_SPACE_DIM_MAX];
        for (int a = 0; a < 3; ++a)
            for (int r = 0; r < 3; ++r) d[a][r] = (r < 2 ? f : 1.0) * m[r][a];
        for (int r = 0; r < 3; ++r) origin[r] = (r < 2 ? f : 1.0) * m[r][3];
        nrrdAxisInfoSet_va(nrrd.get(), nrrdAxisInfoSpaceDirection, d[0], d[1], d[2]);
        nrrdSpaceOriginSet(nrrd.get(), origin);
    } else {
        nrrdAxisInfoSet_va(nrrd.get(), nrrdAxisInfoSpacing, vs[0], vs[1], vs[2]);
    }
    NrrdIoState* nio = nrrdIoStateNew();
    nio->encoding = nrrdEncodingGzip;
    const int err = nrrdSave(path.c_str(), nrrd.get(), nio);
    nrrdIoStateNix(nio);
    if (err) {
        char* e = biffGetDone(NRRD);
        const std::string msg = e ? oneLine(e) : "unknown error";
        free(e);
        throw FileError(path, "cannot write NRRD: " + msg);
    }
}

} // namespace

void writeDense(const std::string& path, const openvdb::FloatGrid& grid, const openvdb::CoordBBox& box,
                const std::string& format, const DenseWriteOptions& wo)
{
    // the transform with box.min() as the first voxel, in the file's column-vector form
    double m[3][4];
    affineMatrix(grid.transform(), m);
    {
        const auto o = grid.transform().indexToWorld(box.min());
        for (int r = 0; r < 3; ++r) m[r][3] = o[r];
    }
    std::vector<float> values = denseValues(grid, box);
    const auto vs = grid.voxelSize();
    if (format == "raw") writeRawDense(path, values);
    else if (format == "nii") writeNiftiDense(path, values, box.dim(), vs, m, wo);
    else if (format == "nrrd") writeNrrdDense(path, values, box.dim(), vs, m, wo);
    else throw UsageError("unknown dense format '" + format + "' (nii|nrrd|raw)");
}

} // namespace exshade::io
