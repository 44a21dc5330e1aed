// exshade/io/volume.h — import of scalar volumes (OpenVDB, NIfTI-1, NRRD, raw) as a float grid.
// Contract: the result is a FloatGrid named "density", class fog volume, whose transform maps
// voxels to the input's world frame (docs/FRAMES.md): the NIfTI sform (else qform), NRRD's space
// directions and origin (converted to RAS+), a .vdb's own transform -- spacing, rotations and axis
// flips included (anisotropic spacing survives). A transform exshade cannot represent (non-linear,
// degenerate, sheared) is refused with a FileError. Values keep their units unless a
// window or percentile normalization was asked for, and that is recorded. Throws FileError naming
// the file for anything unreadable, truncated, of the wrong type or holding NaN/Inf voxels.
// Not thread-safe per call only in that it writes nothing shared: calls may run concurrently.
#pragma once
#include "io/frame.h"
#include <openvdb/openvdb.h>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace exshade::io {

enum class RawType { U8, I8, U16, I16, U32, I32, U64, I64, F32, F64 };

/// Parameters of a headerless ("raw") file, and the import options common to every format.
struct ImportOptions {
    std::string grid;                       ///< .vdb: the float grid to read (empty: the first)
    // raw files: type, offset and endianness given without dims are a usage error
    std::optional<std::array<int, 3>> dims; ///< raw: X,Y,Z, x fastest
    std::optional<RawType> type;            ///< raw: voxel type (default kRawType)
    std::optional<uint64_t> offset;         ///< raw: bytes to skip (a header; default kRawOffset)
    std::optional<bool> bigEndian;          ///< raw: byte order (default kRawBigEndian)
    /// raw: the world direction that is up for a viewer (Volume::up; default +y), non-zero
    std::optional<std::array<double, 3>> up;
    static constexpr RawType kRawType = RawType::U8;
    static constexpr uint64_t kRawOffset = 0;
    static constexpr bool kRawBigEndian = false; ///< little-endian
    std::array<double, 3> spacing{1.0, 1.0, 1.0};
    bool spacingGiven = false;              ///< overrides a format's own spacing when set
    // value transforms
    std::optional<std::array<double, 2>> window;     ///< map [LO,HI] to [0,1], clamped
    std::optional<std::array<double, 2>> percentiles; ///< map [pLO,pHI] percentiles to [0,1]
};

/// What an importer produced.
struct Volume {
    openvdb::FloatGrid::Ptr density;
    /// For dense formats, the index box that holds samples: outside it there is no data and
    /// estimators clamp to its edge. Empty for .vdb input, whose background is part of the field.
    std::optional<openvdb::CoordBBox> dataBox;
    std::string source;        ///< the path read
    std::string format;        ///< "vdb", "nifti", "nrrd", "raw"
    std::string valueTransform = "none"; ///< "none", "window LO,HI", "percentile P,Q -> LO,HI"
    /// What world space means (docs/FRAMES.md): RAS+ for NIfTI with an sform or qform and for
    /// NRRD with an anatomical `space`; None otherwise.
    Frame frame = Frame::None;
    /// Where the transform came from: "sform", "qform", "pixdim" (NIfTI), "space directions",
    /// "spacings" (NRRD), "transform" (.vdb), "spacing" (raw), "--spacing" when overridden.
    std::string frameSource;
    /// The world direction that points "up" for a viewer when nothing else is asked: superior
    /// (+z) in an anatomical frame and for NIfTI without orientation, +y otherwise.
    std::array<double, 3> up{0.0, 1.0, 0.0};
};

/// Imports any supported file, choosing the format by extension (.vdb, .nii, .nii.gz, .nrrd,
/// .nhdr, anything else with options.dims as raw).
/// One input format: its name, the file name endings that select it, and its reader. The one
/// table of formats (readers()) serves importVolume, inputFormat and the tools' help, so
/// exshade-prep and exshade-render accept the same inputs. Raw is chosen by options.dims, not by
/// a name ending.
struct Reader {
    std::string format;                   ///< "vdb", "nifti", "nrrd", "raw"
    std::vector<std::string> extensions;  ///< lower case, with the dot; empty for raw
    std::string description;
    Volume (*read)(const std::string& path, const ImportOptions& options);
};
const std::vector<Reader>& readers();
/// "a.vdb, .nii, .nii.gz, .nrrd, .nhdr, or raw with --dims": for messages and --help.
std::string inputFormatsText();

/// Options that do not apply to the input's format (--grid on NIfTI, raw options without --dims,
/// --spacing on .vdb) throw UsageError before anything is read.
Volume importVolume(const std::string& path, const ImportOptions& options);
/// The format importVolume picks for `path`: "vdb", "raw", "nifti" or "nrrd"; FileError otherwise.
std::string inputFormat(const std::string& path, const ImportOptions& options);
/// Throws UsageError when an option of `o` does not apply to `format`.
void checkOptionsApply(const std::string& path, const std::string& format, const ImportOptions& o);

Volume readVdb(const std::string& path, const std::string& gridName);
Volume readNifti(const std::string& path);
Volume readNrrd(const std::string& path);
Volume readRaw(const std::string& path, const ImportOptions& options);

RawType parseRawType(const std::string& name); ///< u8|i8|u16|i16|u32|i32|u64|i64|f32|f64; UsageError
std::string rawTypeName(RawType t);
std::string rawTypeNames(); ///< "u8|i8|...|f64", for --help
size_t rawTypeSize(RawType t);

/// Builds a fog-volume grid from a dense x-fastest float array of dims[0]*dims[1]*dims[2]
/// values. Voxels equal to the background (the array's minimum) are inactive.
/// Throws FileError(source, ...) on NaN or Inf.
openvdb::FloatGrid::Ptr gridFromDense(const float* values, const std::array<int, 3>& dims,
                                      const std::array<double, 3>& spacing,
                                      const std::string& source);
/// The same with any linear transform (index (0,0,0) is the first value).
openvdb::FloatGrid::Ptr gridFromDense(const float* values, const std::array<int, 3>& dims,
                                      openvdb::math::Transform::Ptr transform, const std::string& source);

/// How writeDense records the grid's transform.
struct DenseWriteOptions {
    /// Write the full transform as an anatomical frame: NIfTI sform (code 1, scanner) or qform
    /// (when `qform`); NRRD space directions and origin in `nrrdSpace`. Off: spacing only.
    bool oriented = false;
    bool qform = false;             ///< NIfTI: store the orientation as qform instead of sform
    std::string nrrdSpace = "RAS";  ///< NRRD: "RAS" or "LPS" (directions converted)
};

/// Writes the grid's values over `box` as a dense float32 file: format "nii" (NIfTI-1, gzip when
/// the path ends in .gz), "nrrd" (gzip encoding) or "raw" (little-endian, no header). Used by the
/// scene generator and the tests; spacing (and with options.oriented the whole transform, voxel
/// `box.min()` becoming the file's first voxel) comes from the grid's transform.
void writeDense(const std::string& path, const openvdb::FloatGrid& grid, const openvdb::CoordBBox& box,
                const std::string& format, const DenseWriteOptions& options = {});

/// A linear transform whose voxel i maps to world (i_x sx, i_y sy, i_z sz); a spacing OpenVDB
/// cannot represent (io::affineTransform's rules) throws FileError naming `source`.
openvdb::math::Transform::Ptr spacingTransform(double sx, double sy, double sz, const std::string& source = "spacing");

/// Applies options.window / options.percentiles to the active values in place, and records it.
void applyValueTransform(Volume& volume, const ImportOptions& options);

} // namespace exshade::io
