// make_fuzz_seeds OUTDIR — writes the seed corpora (small valid files) with exshade's own writers,
// one folder per harness: OUTDIR/<harness>/<name>. Run by scripts/fuzz.sh --seeds; the results are
// committed under fuzz/corpus/. Deterministic.
#include "grids/scenes.h"
#include "io/volume.h"
#include "stack/prepare.h"
#include "stack/stack_file.h"
#include <openvdb/io/File.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

using namespace exshade;

namespace {

std::string gOut;

std::string dir(const std::string& harness)
{
    const std::string d = gOut + "/" + harness;
    ::mkdir(d.c_str(), 0755);
    return d;
}

std::string slurp(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}

void put(const std::string& harness, const std::string& name, const std::string& bytes)
{
    std::ofstream out(dir(harness) + "/" + name, std::ios::binary);
    out << bytes;
}

void writeVdb(const std::string& path, const openvdb::GridCPtrVec& grids, uint32_t compression)
{
    openvdb::io::File f(path);
    f.setCompression(compression);
    f.write(grids, openvdb::MetaMap());
    f.close();
}

} // namespace

int main(int argc, char** argv)
{
    if (argc != 2) { std::fprintf(stderr, "usage: make_fuzz_seeds OUTDIR\n"); return 2; }
    gOut = argv[1];
    ::mkdir(gOut.c_str(), 0755);
    openvdb::initialize();
    const std::string tmp = gOut + "/.tmp";
    ::mkdir(tmp.c_str(), 0755);

    // .vdb: a small stack (density, gradient, two normal levels), full and half precision, and a
    // few plain grids under every compression OpenVDB writes.
    {
        const auto vol = grids::sample(grids::sphere(0.6, 0.3), {10, 10, 10});
        stack::PrepOptions o;
        o.smooth.levels = 2;
        o.threads = 1;
        auto r = stack::prepare(vol, o);
        stack::writeStack(tmp + "/s.vdb", r.stack);
        put("fuzz_vdb", "stack.vdb", slurp(tmp + "/s.vdb"));
        o.half = true;
        auto h = stack::prepare(vol, o);
        stack::writeStack(tmp + "/h.vdb", h.stack);
        put("fuzz_vdb", "stack-half.vdb", slurp(tmp + "/h.vdb"));
    }
    {
        auto f = openvdb::FloatGrid::create(0.0f);
        f->setName("density");
        auto a = f->getAccessor();
        for (int i = 0; i < 12; ++i) a.setValueOn(openvdb::Coord(i, 2 * i, -i), 0.25f * float(i + 1));
        f->tree().addTile(1, openvdb::Coord(64, 64, 64), 0.5f, true); // an active internal tile
        auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
        v->setName("normal");
        v->setVectorType(openvdb::VEC_COVARIANT_NORMALIZE);
        auto b = v->getAccessor();
        for (int i = 0; i < 9; ++i) b.setValueOn(openvdb::Coord(i, 1, 2), openvdb::Vec3s(0.0f, 0.6f, 0.8f));
        f->transform().preScale(openvdb::Vec3d(0.5, 1.0, 2.0));
        const openvdb::GridCPtrVec grids{f, v};
        using namespace openvdb::io;
        const std::pair<const char*, uint32_t> modes[] = {
            {"plain-blosc.vdb", COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK},
            {"plain-zip.vdb", COMPRESS_ZIP | COMPRESS_ACTIVE_MASK},
            {"plain-mask.vdb", COMPRESS_ACTIVE_MASK}}; // (COMPRESS_NONE files are 0.5 MB: no seed)
        for (const auto& [name, c] : modes) {
            writeVdb(tmp + "/p.vdb", grids, c);
            put("fuzz_vdb", name, slurp(tmp + "/p.vdb"));
        }
        auto ls = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(2.0f, openvdb::Vec3f(6.0f), 1.0f, 1.5f);
        ls->setName("ls");
        ls->setSaveFloatAsHalf(true);
        writeVdb(tmp + "/l.vdb", {ls}, COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);
        put("fuzz_vdb", "levelset-half.vdb", slurp(tmp + "/l.vdb"));
    }

    // Dense formats: a 4x5x3 float volume through exshade's writers, and hand-made headers.
    const auto small = grids::sample(grids::sphere(0.6, 0.4), {4, 5, 3});
    const auto box = *small.dataBox;
    io::writeDense(tmp + "/a.nii", *small.density, box, "nii");
    const std::string nii = slurp(tmp + "/a.nii");
    put("fuzz_nifti", "float32.nii", nii);
    put("fuzz_nifti_gz", "float32.nii", std::string("\0\0", 2) + nii);
    put("fuzz_nifti_gz", "float32-cut.nii", std::string("\1\xc0", 2) + nii);
    {   // the same header made into a 16-bit file with a scale
        std::string s = nii.substr(0, 352);
        const int16_t datatype = 4, bitpix = 16; // DT_INT16
        std::memcpy(&s[70], &datatype, 2);
        std::memcpy(&s[72], &bitpix, 2);
        const float slope = 0.5f, inter = 10.0f;
        std::memcpy(&s[112], &slope, 4);
        std::memcpy(&s[116], &inter, 4);
        for (int i = 0; i < 60; ++i) { const int16_t v = int16_t(i * 7 - 100); s.append(reinterpret_cast<const char*>(&v), 2); }
        put("fuzz_nifti", "int16-scaled.nii", s);
        put("fuzz_nifti_gz", "int16-scaled.nii", std::string("\0\0", 2) + s);
    }
    io::writeDense(tmp + "/a.nrrd", *small.density, box, "nrrd");
    put("fuzz_nrrd", "float-gzip.nrrd", slurp(tmp + "/a.nrrd"));
    {
        std::string raw;
        for (int i = 0; i < 60; ++i) raw += char(i * 4);
        put("fuzz_nrrd", "uchar-raw.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 5 3\nspacings: 1 2 0.5\nencoding: raw\n\n" + raw);
        std::string s16;
        for (int i = 0; i < 60; ++i) { const uint16_t v = uint16_t(i * 1000); s16 += char(v >> 8); s16 += char(v & 0xff); }
        put("fuzz_nrrd", "ushort-bigendian.nrrd",
            "NRRD0005\ntype: unsigned short\ndimension: 3\nspace: left-posterior-superior\nsizes: 4 5 3\n"
            "space directions: (1,0,0) (0,1.5,0) (0,0,2)\nspace origin: (0,0,0)\nendian: big\nencoding: raw\n\n" + s16);
        put("fuzz_nrrd", "ascii.nrrd",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n\n0 1 2 3 4 5 6 7\n");
        put("fuzz_nrrd_detached", "raw.nhdr",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 5 3\nencoding: raw\ndata file: data.raw\n" + std::string(1, '\0') + raw);
        // gzip data: the data bytes are a gzip stream
        const std::string gz = slurp(tmp + "/a.nrrd");
        const auto at = gz.find("\n\n");
        put("fuzz_nrrd_detached", "gzip.nhdr",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 5 3\nendian: little\nencoding: gzip\ndata file: data.raw.gz\n" +
            std::string(1, '\0') + gz.substr(at + 2));
        put("fuzz_nrrd_detached", "skip.nhdr",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nbyte skip: 4\nencoding: raw\ndata file: data.raw\n" +
            std::string(1, '\0') + "HEAD" + raw.substr(0, 8));
        // raw: 16 bytes of options (dims-1 as 3 x u16, type, endian, offset u64), then the file
        auto rawSeed = [&](uint16_t x, uint16_t y, uint16_t z, uint8_t type, uint8_t big, uint64_t off, const std::string& file) {
            std::string s(16, '\0');
            const uint16_t d[3] = {uint16_t(x - 1), uint16_t(y - 1), uint16_t(z - 1)};
            std::memcpy(&s[0], d, 6);
            s[6] = char(type);
            s[7] = char(big);
            std::memcpy(&s[8], &off, 8);
            return s + file;
        };
        put("fuzz_raw", "u8.raw", rawSeed(4, 5, 3, 0, 0, 0, raw));
        put("fuzz_raw", "u16-big-offset.raw", rawSeed(4, 5, 3, 2, 1, 6, "header" + s16));
        std::string f32;
        for (int i = 0; i < 8; ++i) { const float v = float(i) * 0.5f; f32.append(reinterpret_cast<const char*>(&v), 4); }
        put("fuzz_raw", "f32.raw", rawSeed(2, 2, 2, 8, 0, 0, f32));
    }

    // Transfer functions.
    put("fuzz_tf_json", "value.json",
        "{\"space\": \"value\", \"points\": [[0, 0, 0, 0, 0], [0.3, 1, 0.5, 0.2, 0.1], [1, 1, 1, 1, 0.8]]}\n");
    put("fuzz_tf_json", "normalized.json",
        "{\"space\": \"normalized\", \"points\": [[-0.2, 0.1, 0.1, 0.1, 0], [0.5, 0.9, 0.8, 0.7, 0.3], [1.5, 1, 1, 1, 1]]}\n");
    put("fuzz_colormap_json", "paraview.json",
        "[{\"ColorSpace\": \"Diverging\", \"Name\": \"Cool to Warm\", \"RGBPoints\": [0, 0.23, 0.299, 0.754, "
        "0.5, 0.865, 0.865, 0.865, 1, 0.706, 0.016, 0.15], \"Points\": [0, 0, 0.5, 0, 1, 0.9, 0.5, 0]}]\n");
    put("fuzz_colormap_json", "paraview-rgb-only.json",
        "[{\"Name\": \"gray\", \"RGBPoints\": [-1000, 0, 0, 0, 3000, 1, 1, 1]}]\n");

    // Option lists (NUL-separated arguments).
    auto args = [](std::initializer_list<const char*> l) {
        std::string s;
        for (const char* a : l) { if (!s.empty()) s += '\0'; s += a; }
        return s;
    };
    put("fuzz_options_prep", "nifti", args({"scan.nii.gz", "-o", "s.vdb", "--estimator", "lr4d", "--filter", "bilateral", "--levels", "4", "--sigma", "0.8"}));
    put("fuzz_options_prep", "raw", args({"head.den", "-o=h.vdb", "--dims", "128,128,84", "--type", "u16", "--offset", "62", "--endian", "big", "--spacing", "2,2,2", "--window", "0,4095", "--threads", "1"}));
    put("fuzz_options_prep", "range", args({"a.vdb", "-o", "b.vdb", "--range", "0.2,0.9", "--percentile", "1,99", "--half", "--quiet"}));
    put("fuzz_options_render", "exaggerated", args({"s.vdb", "-o", "a.exr", "--preview", "a.png", "--shading", "exaggerated", "--exaggeration", "8", "--levels", "3", "--res", "64,48"}));
    put("fuzz_options_render", "camera", args({"s.vdb", "-o", "a.exr", "--azimuth", "30", "--elevation", "-20", "--fov", "40", "--step", "0.5", "--turntable", "4", "--threads", "2"}));
    put("fuzz_options_render", "weights", args({"s.vdb", "-o", "a.exr", "--weights", "1,0.5,0.25", "--base-weight", "0.5", "--ambient", "0.1", "--tf", "ct-bone"}));
    put("fuzz_options_render", "repeat", args({"s.vdb", "-o", "a.exr", "--repeat", "3", "--verbose", "--depth", "--normals"}));
    put("fuzz_options_inspect", "check", args({"a.vdb", "b.vdb", "--check", "--json"}));
    put("fuzz_options_inspect", "slice", args({"a.vdb", "--slice", "normal_level_2:z:90", "-o", "s.png"}));
    // Viewer queries (a URL's query string).
    put("fuzz_view_request", "render", "token=abc&exaggeration=4&view=superior&res=256,256&stream=s1");
    put("fuzz_view_request", "exr", "stack=1&format=exr&layers=1&depth=1&normals=1&shading=exaggerated&levels=3&weights=1,0.5");
    put("fuzz_view_request", "pick", "eye=1.5,-2.25,3e2&lookat=0,0,0&up=0,0,1&x=12.5&y=40&focus=1,2,3&focus-radius=20&light=-1,1,1");
    put("fuzz_view_request", "forbidden", "tf=ct-bone&no-skip=1&ortho=0&termination=0.99&background=0.1%2C0.2%2C0.3&output=%2Ftmp%2Fx.exr");
    std::remove((tmp + "/s.vdb").c_str());
    std::remove((tmp + "/h.vdb").c_str());
    std::remove((tmp + "/p.vdb").c_str());
    std::remove((tmp + "/l.vdb").c_str());
    std::remove((tmp + "/a.nii").c_str());
    std::remove((tmp + "/a.nrrd").c_str());
    ::rmdir(tmp.c_str());
    return 0;
}
