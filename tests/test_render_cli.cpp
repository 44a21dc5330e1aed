// exshade-render end to end: a stack and a plain .vdb to EXR and PNG; bad input rejected.
#include "image/image_io.h"
#include "io/volume.h"
#include "io/vdb_write.h"
#include "shading/shading.h"
#include "stack/stack_file.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <nifti1_io.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

using namespace exshade;

namespace {

std::string dir()
{
    static const std::string d = tst::tempDir("rendercli");
    return d;
}

/// A small stack made by the real tools.
std::string stackFile()
{
    const std::string vdb = dir() + "/torus.vdb", st = dir() + "/torus.stack.vdb";
    if (!tst::exists(st)) {
        std::string log;
        EXPECT_EQ(tst::run(std::string(EXSHADE_SCENES) + " torus -o " + vdb + " --size 48,48,48", &log), 0) << log;
        EXPECT_EQ(tst::run(tst::bin("exshade-prep") + " " + vdb + " -o " + st + " --quiet", &log), 0) << log;
    }
    return st;
}

int lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

void expectFailure(const std::string& args, const std::string& out, const std::string& mention, int status = 1)
{
    std::string log;
    const int rc = tst::run(tst::bin("exshade-render") + " " + args + " -o " + out + " --preview " + out + ".png", &log);
    EXPECT_EQ(rc, status) << log;
    EXPECT_EQ(lines(log), 1) << log;
    EXPECT_EQ(log.rfind("exshade-render: error: ", 0), 0u) << log;
    EXPECT_NE(log.find(mention), std::string::npos) << log;
    EXPECT_FALSE(tst::exists(out));
    EXPECT_FALSE(tst::exists(out + ".png"));
}

} // namespace

TEST(RenderCli, AStackBecomesAnExrAndAPreview)
{
    const std::string out = dir() + "/t.exr";
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + out + " --preview " + dir() +
                           "/t.png --res 64,48 --depth --normals --verbose", &log), 0) << log;
    EXPECT_NE(log.find("samples/s"), std::string::npos) << log;
    const auto exr = image::readExr(out);
    EXPECT_EQ(exr.width, 64);
    EXPECT_EQ(exr.height, 48);
    EXPECT_EQ(exr.channels.size(), 8u);
    EXPECT_NE(exr.attributes.at("commandLine").find("--res 64,48"), std::string::npos);
    EXPECT_TRUE(tst::exists(dir() + "/t.png"));
}

TEST(RenderCli, APlainVdbIsRenderedWithANote)
{
    stackFile();
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + dir() + "/torus.vdb -o " + dir() + "/p.exr --res 32,32", &log), 0) << log;
    EXPECT_NE(log.find("not an exshade stack"), std::string::npos) << log;
}

TEST(RenderCli, TurntableWritesNumberedFrames)
{
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + dir() + "/tt.exr --res 16,16 --turntable 3", &log), 0) << log;
    for (const char* f : {"/tt_0000.exr", "/tt_0001.exr", "/tt_0002.exr"}) EXPECT_TRUE(tst::exists(dir() + f)) << f;
}

TEST(RenderCli, TurntableFramesAreTheSingleRendersAtTheirAzimuths)
{
    // frame f of N is the picture at --azimuth + 360 f / N; the frames take turns in two images,
    // each rendered while the other is written, and still equal one render each, bit for bit
    for (const std::string mode : {"", " --depth --normals --layers"}) {
        const std::string base = dir() + "/ttsame";
        const std::string common = " --res 24,20 --float --quiet" + mode;
        std::string log;
        const std::string turntable = " -o " + base + ".exr --turntable 3 --azimuth 10";
        ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + turntable + common, &log), 0) << log;
        for (int f = 0; f < 3; ++f) {
            const std::string one = dir() + "/ttsame-one.exr";
            const int azimuth = 10 + 360 * f / 3;
            ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + one + " --azimuth " +
                                   std::to_string(azimuth) + common, &log), 0) << log;
            char frame[32];
            std::snprintf(frame, sizeof frame, "_%04d.exr", f);
            const auto a = image::readExr(base + frame), b = image::readExr(one);
            EXPECT_EQ(a.pixelType, "float") << frame << mode;
            ASSERT_EQ(a.pixels.size(), b.pixels.size()) << frame << mode;
            EXPECT_EQ(a.channels, b.channels) << frame << mode;
            EXPECT_EQ(a.pixels, b.pixels) << frame << mode;
            EXPECT_GT(*std::max_element(a.pixels.begin(), a.pixels.end()), 0.0f) << "something was rendered" << frame;
            for (const char* key : {"azimuth", "eye", "lookat", "up"})
                EXPECT_EQ(a.attributes.at(key), b.attributes.at(key)) << key << frame;
        }
    }
}

TEST(RenderCli, AStackWithAMissingLevelFails)
{
    const std::string bad = dir() + "/missing.vdb";
    tst::rewriteVdb(stackFile(), bad, tst::withoutGrid("normal_level_1"));
    expectFailure(bad, dir() + "/missing.exr", "normal_level_1");
}

TEST(RenderCli, AVdbWithoutAFloatGridFails)
{
    const std::string bad = dir() + "/vec.vdb";
    auto g = openvdb::Vec3SGrid::create();
    g->setName("velocity");
    g->tree().setValue(openvdb::Coord(0), openvdb::Vec3s(1.0f));
    io::writeVdbAtomically(bad, {g}, openvdb::MetaMap());
    expectFailure(bad, dir() + "/vec.exr", "no float grid");
}

TEST(RenderCli, AMalformedTransferFunctionFails)
{
    const std::string tf = dir() + "/bad.json";
    std::ofstream(tf) << "{\"points\": [[0, 1, 1, 1, 0], [1, 1, 1 ";
    expectFailure(stackFile() + " --tf " + tf, dir() + "/tf.exr", "bad.json");
    const std::string tf2 = dir() + "/range.json";
    std::ofstream(tf2) << "{\"points\": [[0, 1, 1, 1, 0], [1, 2, 1, 1, 1]]}";
    expectFailure(stackFile() + " --tf " + tf2, dir() + "/tf2.exr", "[0, 1]");
    expectFailure(stackFile() + " --tf no-such-preset", dir() + "/tf3.exr", "no-such-preset");
}

TEST(RenderCli, ATransferFunctionWithValuesOfTheWrongTypeOrRangeIsOneFileError)
{
    // each value of the wrong JSON type (fuzz_tf_json, finding 16: "space" an array made the JSON
    // library throw its own type error) or out of range is refused with the file named, exit 1,
    // no image
    const std::pair<const char*, const char*> cases[] = {
        {"{\"space\": [[-5.2, 0.1, 0.1, 0.1, 0]], \"points\": [[0, 1, 1, 1, 0], [1, 1, 1, 1, 1]]}", "\"space\""},
        {"{\"space\": 3, \"points\": [[0, 1, 1, 1, 0], [1, 1, 1, 1, 1]]}", "\"space\""},
        {"{\"points\": {\"x\": 1}}", "points"},
        {"{\"points\": [[0, 1, \"1\", 1, 0], [1, 1, 1, 1, 1]]}", "number"},
        {"[{\"RGBPoints\": \"0 0 0 0\"}]", "RGBPoints"},
        {"[{\"RGBPoints\": [0, 0, 0, 1, 1, 1, 0, 0], \"Points\": [0, null, 0.5, 0]}]", "number"},
        // fuzz_colormap_json, finding 17: a finite double beyond float's range made the table NaN
        {"[{\"RGBPoints\": [4e67, 0.2, 0.3, 0.7, 5e67, 0.8, 0.8, 0.8]}]", "1e30"},
        {"{\"points\": [[-1e31, 1, 1, 1, 0], [1, 1, 1, 1, 1]]}", "1e30"},
    };
    int i = 0;
    for (const auto& [text, what] : cases) {
        const std::string tf = dir() + "/type" + std::to_string(i) + ".json";
        std::ofstream(tf) << text;
        SCOPED_TRACE(text);
        const std::string out = dir() + "/type" + std::to_string(i++) + ".exr";
        expectFailure(stackFile() + " --tf " + tf, out, what);
        std::string log;
        tst::run(tst::bin("exshade-render") + " " + stackFile() + " --tf " + tf + " -o " + out, &log);
        EXPECT_NE(log.find(tf), std::string::npos) << log;
    }
}

TEST(RenderCli, ATransferFunctionFileWorksInBothFormats)
{
    const std::string own = dir() + "/own.json", pv = dir() + "/pv.json";
    std::ofstream(own) << "{\"space\": \"normalized\", \"points\": [[0, 1, 0.5, 0.2, 0], [0.5, 1, 0.9, 0.8, 0.8]]}";
    std::ofstream(pv) << "[{\"Name\": \"test\", \"ColorSpace\": \"RGB\", \"RGBPoints\": [0, 0, 0, 1, 1, 1, 0, 0]}]";
    std::string log;
    EXPECT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + dir() + "/own.exr --res 16,16 --tf " + own, &log), 0) << log;
    EXPECT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + dir() + "/pv.exr --res 16,16 --tf " + pv, &log), 0) << log;
}

TEST(RenderCli, ABadResolutionIsBadUsage)
{
    expectFailure(stackFile() + " --res 0,10", dir() + "/res.exr", "--res", 2);
    expectFailure(stackFile() + " --res 64", dir() + "/res.exr", "--res", 2);
    expectFailure(stackFile() + " --res 99999,10", dir() + "/res.exr", "--res", 2);
}

TEST(RenderCli, ATerminationOutsideItsRangeIsBadUsage)
{
    for (const char* bad : {"0.5", "0", "1.01", "nan", "-inf", "x"}) {
        SCOPED_TRACE(bad);
        expectFailure(stackFile() + " --termination " + bad, dir() + "/term.exr", "--termination", 2);
    }
    std::string log;
    const std::string out = dir() + "/term1.exr";
    ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + out + " --res 16,16 --termination 1", &log), 0)
        << log;
    EXPECT_EQ(image::readExr(out).attributes.at("termination"), std::to_string(1.0));
}

TEST(RenderCli, AnUnwritableOutputFails)
{
    expectFailure(stackFile(), dir() + "/no/such/dir/x.exr", "x.exr");
}

TEST(RenderCli, HelpListsEveryShadingOptionWithItsDefault)
{
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-render") + " --help", &log), 0);
    for (const char* opt : {"--shading", "--exaggeration", "--level ", "--levels", "--weights", "--weight-scheme", "--detail",
                            "--base-weight", "--base-exaggeration", "--light-projection", "--combine", "--focus",
                            "--focus-radius", "--ambient", "--layers", "--light"})
        EXPECT_NE(log.find(opt), std::string::npos) << opt;
    EXPECT_NE(log.find(shading::Params{}.normalizeLight ? "(default: unit)" : "(default: raw)"), std::string::npos) << log;
    EXPECT_NE(log.find("(default: " + shading::combineName(shading::Params{}.combine) + ")"), std::string::npos) << log;
    EXPECT_NE(log.find("(default: " + shading::weightSchemeName(shading::kDefaultWeightScheme) + ")"), std::string::npos) << log;
}

TEST(RenderCli, LayersAreWrittenWithTheirCoefficients)
{
    const std::string out = dir() + "/layers.exr";
    std::string log;
    ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + out + " --res 48,48 --layers --float --quiet",
                       &log), 0) << log;
    const auto exr = image::readExr(out);
    auto has = [&](const std::string& c) { return std::find(exr.channels.begin(), exr.channels.end(), c) != exr.channels.end(); };
    for (const char* c : {"albedo.R", "scale0.R", "scale1.G", "scale2.B", "base.R"}) EXPECT_TRUE(has(c)) << c;
    for (const char* a : {"layers.offset", "layers.coef.scale0", "layers.coef.base"}) EXPECT_TRUE(exr.attributes.count(a)) << a;
}

TEST(RenderCli, OptionsForAnotherModelAreBadUsage)
{
    const std::string out = dir() + "/bad-model.exr";
    expectFailure(stackFile() + " --shading lit --layers", out, "--layers", 2);
    expectFailure(stackFile() + " --shading lit --focus 0,0,0", out, "--focus", 2);
    expectFailure(stackFile() + " --level 2", out, "--level", 2);
    expectFailure(stackFile() + " --shading lit --level 7", out, "--level 7", 2);
    expectFailure(stackFile() + " --focus-radius 3", out, "--focus", 2);
    expectFailure(stackFile() + " --combine sometimes", out, "--combine", 2);
}

TEST(RenderCli, AnOutputThatIsNotExrIsBadUsage)
{
    // -o writes linear, premultiplied EXR; an 8-bit PNG of those values would be a wrong picture
    expectFailure(stackFile(), dir() + "/out.png", "must end in .exr", 2);
    expectFailure(stackFile(), dir() + "/out", "must end in .exr", 2);
}

TEST(RenderCli, AZeroOrParallelUpIsBadUsage)
{
    expectFailure(stackFile() + " --up 0,0,0", dir() + "/up0.exr", "--up", 2);
    expectFailure(stackFile() + " --eye 0,0,5 --lookat 0,0,0 --up 0,0,1", dir() + "/up1.exr", "--up", 2);
}

TEST(RenderCli, GridOnAStackAndViewWithoutAnatomyAreBadUsage)
{
    expectFailure(stackFile() + " --grid density", dir() + "/g.exr", "--grid", 2);
    expectFailure(stackFile() + " --view left", dir() + "/v.exr", "anatomical", 2);
    expectFailure(stackFile() + " --view sideways", dir() + "/v2.exr", "--view", 2);
}

TEST(RenderCli, ANamedViewOfAnAnatomicalVolumeIsRecordedInTheExr)
{
    const std::string nii = dir() + "/torus.nii", st = dir() + "/torus-nii.vdb", out = dir() + "/view.exr";
    std::string log;
    ASSERT_EQ(tst::run(std::string(EXSHADE_SCENES) + " torus -o " + nii + " --size 32,32,32 --format nii", &log), 0) << log;
    // give it an sform (RAS), as a scanner would
    {
        nifti_image* nim = nifti_image_read(nii.c_str(), 1);
        ASSERT_TRUE(nim);
        nim->sform_code = 1;
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) nim->sto_xyz.m[r][c] = r == c ? 1.0f : 0.0f;
        nifti_image_write(nim);
        nifti_image_free(nim);
    }
    ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + nii + " -o " + st + " --quiet --levels 2", &log), 0) << log;
    ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + st + " -o " + out + " --res 24,24 --view superior --quiet", &log), 0) << log;
    const auto exr = image::readExr(out);
    EXPECT_EQ(exr.attributes.at("frame"), "RAS");
    EXPECT_EQ(exr.attributes.at("view"), "superior");
    EXPECT_EQ(exr.attributes.at("up"), "0,1,0"); // anterior up when looking down from the top
    ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + st + " -o " + out + " --res 24,24 --quiet", &log), 0) << log;
    EXPECT_EQ(image::readExr(out).attributes.at("view"), "left") << "the default view of an anatomical frame";
    // render reads what prep reads: the NIfTI file itself
    ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + nii + " -o " + out + " --res 24,24 --view anterior", &log), 0) << log;
    EXPECT_EQ(image::readExr(out).attributes.at("frame"), "RAS");
}

namespace {

/// Colin27 re-stored with the same scanner-space image: "LAS" (x reversed, the sform's first
/// column negated) or "ARS" (the first two voxel axes swapped, and the sform's columns).
void restore(const std::string& src, const std::string& dst, const std::string& how)
{
    nifti_image* nim = nifti_image_read(src.c_str(), 1);
    ASSERT_TRUE(nim && nim->datatype == DT_UINT8);
    const mat44 m = nim->sform_code > 0 ? nim->sto_xyz : nim->qto_xyz;
    const int nx = nim->nx, ny = nim->ny, nz = nim->nz;
    const auto* in = static_cast<const uint8_t*>(nim->data);
    std::vector<uint8_t> out(size_t(nx) * ny * nz);
    mat44 a = m;
    if (how == "LAS") {
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) out[(size_t(k) * ny + j) * nx + (nx - 1 - i)] = in[(size_t(k) * ny + j) * nx + i];
        for (int r = 0; r < 3; ++r) {
            a.m[r][3] = m.m[r][3] + float(nx - 1) * m.m[r][0];
            a.m[r][0] = -m.m[r][0];
        }
    } else {
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) out[(size_t(k) * nx + i) * ny + j] = in[(size_t(k) * ny + j) * nx + i];
        for (int r = 0; r < 3; ++r) std::swap(a.m[r][0], a.m[r][1]);
        std::swap(nim->nx, nim->ny);
        std::swap(nim->dim[1], nim->dim[2]);
        std::swap(nim->dx, nim->dy);
        std::swap(nim->pixdim[1], nim->pixdim[2]);
    }
    std::memcpy(nim->data, out.data(), out.size());
    nim->sform_code = 1;
    nim->sto_xyz = a;
    nim->qform_code = 0;
    ASSERT_EQ(nifti_set_filenames(nim, dst.c_str(), 0, 1), 0);
    nifti_image_write(nim);
    nifti_image_free(nim);
}

} // namespace

TEST(RenderCli, Colin27InAnyVoxelOrderRendersTheSameDefaultLitPicture)
{
    // the issue's measurement: ch2bet, re-stored LAS and ARS (the same scanner-space image),
    // with the default camera and lit shading, must give one picture (a mirrored brain is wrong)
    const std::string src = "/usr/share/mricron/templates/ch2bet.nii.gz";
    if (!tst::exists(src)) GTEST_SKIP() << src << " is missing: scripts/setup.sh installs mricron-data";
    std::vector<image::ExrContents> exr;
    for (const std::string how : {"RAS", "LAS", "ARS"}) {
        const std::string nii = how == "RAS" ? src : dir() + "/ch2bet-" + how + ".nii.gz";
        if (how != "RAS") restore(src, nii, how);
        const std::string st = dir() + "/ch2bet-" + how + ".vdb", out = dir() + "/ch2bet-" + how + ".exr";
        std::string log;
        ASSERT_EQ(tst::run(tst::bin("exshade-prep") + " " + nii + " -o " + st + " --quiet --levels 1", &log), 0) << log;
        ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + st + " -o " + out + " --shading lit --res 96,96 --float --quiet", &log), 0) << log;
        exr.push_back(image::readExr(out));
    }
    for (size_t v = 1; v < exr.size(); ++v) {
        ASSERT_EQ(exr[v].pixels.size(), exr[0].pixels.size());
        double s = 0, mx = 0;
        for (size_t i = 0; i < exr[0].pixels.size(); ++i) {
            const double d = double(exr[v].pixels[i]) - double(exr[0].pixels[i]);
            s += d * d;
            mx = std::max(mx, std::fabs(d));
        }
        const double rms = std::sqrt(s / double(exr[0].pixels.size()));
        std::printf("%s vs RAS: RMS %.2g max %.2g\n", v == 1 ? "LAS" : "ARS", rms, mx);
        // the same values at the same world points: only float rounding differs (see test_frame)
        EXPECT_LT(rms, 2e-4);
        EXPECT_LT(mx, 5e-3);
    }
}

TEST(RenderCli, ReadsTheFormatsPrepReads)
{
    // one reader table serves both tools: every named format of it renders directly
    for (const auto& r : io::readers()) {
        if (r.extensions.empty()) continue; // raw needs --dims, an exshade-prep option
        const std::string format = r.format == "nifti" ? "nii" : r.format;
        const std::string in = dir() + "/sphere-direct" + r.extensions[0], out = dir() + "/direct-" + r.format + ".exr";
        std::string log;
        ASSERT_EQ(tst::run(std::string(EXSHADE_SCENES) + " sphere -o " + in + " --size 24,24,24 --format " + format, &log), 0) << log;
        ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + in + " -o " + out + " --res 16,16 --quiet", &log), 0) << r.format << ": " << log;
        EXPECT_TRUE(tst::exists(out)) << r.format;
    }
}

TEST(RenderCli, AFocusRendersWithTheDefaultRadiusOrAGivenOneAndAFarOneRemovesTheDetail)
{
    // --focus alone once failed ("--focus-radius must be > 0"): its default radius was set after
    // the scene, which checks the options, had been built
    const std::string base = dir() + "/focus";
    std::string log;
    auto render = [&](const std::string& name, const std::string& args) {
        log.clear();
        EXPECT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + base + name + ".exr --res 48,48 --float --quiet " +
                               args, &log), 0) << args << ": " << log;
        return image::readExr(base + name + ".exr");
    };
    const auto all = render("-none", "--layers");
    const std::string centre = all.attributes.at("lookat");
    const auto near = render("-default", "--layers --focus " + centre);
    const auto given = render("-given", "--layers --focus " + centre + " --focus-radius 1e6");
    const auto far = render("-far", "--layers --focus 1e6,0,0 --focus-radius 1");
    ASSERT_EQ(all.pixels.size(), near.pixels.size());
    ASSERT_EQ(all.pixels.size(), far.pixels.size());
    ASSERT_EQ(all.pixels.size(), given.pixels.size());
    ASSERT_EQ(all.channels, far.channels);
    const auto ch = [&](const image::ExrContents& e, const std::string& name) {
        return size_t(std::find(e.channels.begin(), e.channels.end(), name) - e.channels.begin());
    };
    const size_t nc = all.channels.size(), scale0 = ch(all, "scale0.R");
    ASSERT_LT(scale0, nc);
    double dNear = 0, dGiven = 0, farScale = 0, allScale = 0;
    for (size_t i = 0; i < all.pixels.size(); ++i) {
        dNear = std::max(dNear, double(std::fabs(near.pixels[i] - all.pixels[i])));
        dGiven = std::max(dGiven, double(std::fabs(given.pixels[i] - all.pixels[i])));
    }
    for (size_t p = 0; p < all.pixels.size() / nc; ++p) {
        farScale += std::fabs(far.pixels[p * nc + ch(far, "scale0.R")]);
        allScale += std::fabs(all.pixels[p * nc + scale0]);
    }
    EXPECT_GT(dNear, 1e-3) << "the default radius (a quarter of the scene) fades some detail";
    EXPECT_LT(dGiven, 1e-4) << "a radius far beyond the scene keeps all of it";
    EXPECT_GT(allScale, 1.0) << "the scene has detail";
    EXPECT_EQ(farScale, 0.0) << "a focus a million radii away removes it";
}

TEST(RenderCli, RepeatedRendersWriteTheSameImageAndReportBothTimes)
{
    // --repeat renders one frame N times in one process (a renderer's later frames, as VTK's are
    // timed): the image written is the one a single render writes, and --verbose reports the
    // first render apart from the median of the others
    for (const std::string mode : {"", " --depth --normals"}) {
        const std::string one = dir() + "/rep1.exr", five = dir() + "/rep5.exr";
        std::string log;
        ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + one + " --res 40,32 --float --quiet" + mode, &log), 0) << log;
        ASSERT_EQ(tst::run(tst::bin("exshade-render") + " " + stackFile() + " -o " + five + " --res 40,32 --float --verbose --repeat 5" + mode,
                           &log), 0) << log;
        // a "first" line and a "render" line, each with its time: 5 renders ran
        EXPECT_NE(log.find("\n  first "), std::string::npos) << log;
        EXPECT_NE(log.find("(the first of 5 renders; render: the median of the other 4)"), std::string::npos) << log;
        EXPECT_NE(log.find("\n  render "), std::string::npos) << log;
        const auto a = image::readExr(one), b = image::readExr(five);
        ASSERT_EQ(a.pixels.size(), b.pixels.size()) << mode;
        EXPECT_EQ(a.channels, b.channels) << mode;
        EXPECT_EQ(a.pixels, b.pixels) << mode;
        EXPECT_GT(*std::max_element(a.pixels.begin(), a.pixels.end()), 0.0f) << "something was rendered" << mode;
    }
    expectFailure(stackFile() + " --repeat 0", dir() + "/rep0.exr", "--repeat", 2);
}
