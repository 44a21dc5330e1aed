// The world frame: transforms from every format, gradients in world space under rotated, flipped
// and anisotropic maps, convergence orders, and "the same world image renders the same picture
// whatever the voxel order, the transform or the file format".
#include "common/error.h"
#include "gradient/gradient.h"
#include "io/frame.h"
#include "io/volume.h"
#include "render/renderer.h"
#include "stack/prepare.h"
#include "support/testing.h"
#include <gtest/gtest.h>
#include <nifti1_io.h>
#include <openvdb/tools/Dense.h>
#include <openvdb/io/File.h>
#include <cmath>
#include <set>
#include <functional>

using namespace exshade;
using openvdb::Coord;
using openvdb::CoordBBox;
using openvdb::Vec3d;

namespace {

/// A transform from three world column vectors and the world position of voxel (0,0,0).
openvdb::math::Transform::Ptr xformOf(const Vec3d& c0, const Vec3d& c1, const Vec3d& c2, const Vec3d& origin)
{
    const double m[3][4] = {{c0[0], c1[0], c2[0], origin[0]}, {c0[1], c1[1], c2[1], origin[1]}, {c0[2], c1[2], c2[2], origin[2]}};
    return io::affineTransform(m);
}

Vec3d rotZ(const Vec3d& v, double deg)
{
    const double a = deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
    return Vec3d(c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]);
}

Vec3d rotAxis(const Vec3d& v, Vec3d k, double deg)
{
    k.normalize();
    const double a = deg * M_PI / 180.0;
    return v * std::cos(a) + k.cross(v) * std::sin(a) + k * (k.dot(v)) * (1 - std::cos(a));
}

/// A dense float grid over [0, n)^3 of `f` at the voxel centres of `xf`.
openvdb::FloatGrid::Ptr sampleField(const std::function<double(const Vec3d&)>& f, openvdb::math::Transform::Ptr xf,
                                    const std::array<int, 3>& n)
{
    std::vector<float> v(size_t(n[0]) * n[1] * n[2]);
    size_t q = 0;
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) v[q++] = float(f(xf->indexToWorld(Coord(i, j, k))));
    return io::gridFromDense(v.data(), n, xf, "mem");
}

openvdb::MaskGrid::Ptr maskOf(const std::vector<Coord>& cs)
{
    auto m = openvdb::MaskGrid::create(false);
    for (const auto& c : cs) m->tree().setValueOn(c);
    return m;
}

} // namespace

TEST(Frame, AxisHelpersOnRotatedFlippedAnisotropicAndShearedMaps)
{
    const Vec3d s(0.5, 1.25, 3.0);
    const Vec3d c0 = rotAxis(Vec3d(s[0], 0, 0), Vec3d(1, 2, 3), 37), c1 = rotAxis(Vec3d(0, s[1], 0), Vec3d(1, 2, 3), 37),
                c2 = rotAxis(Vec3d(0, 0, -s[2]), Vec3d(1, 2, 3), 37); // a reflection: det < 0
    const auto xf = xformOf(c0, c1, c2, Vec3d(4, -5, 6));
    const Vec3d sp = io::axisSpacing(*xf);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(sp[a], s[a], 1e-12);
    EXPECT_TRUE(io::isOrthogonalAxes(*xf));
    // R diag(s) reproduces the linear part, and R is orthonormal
    const openvdb::Mat3d R = io::axisRotation(*xf);
    for (int a = 0; a < 3; ++a) {
        const Vec3d col(R(0, a), R(1, a), R(2, a));
        const Vec3d want = io::axisVector(*xf, a);
        for (int r = 0; r < 3; ++r) EXPECT_NEAR(col[r] * s[a], want[r], 1e-12);
        EXPECT_NEAR(col.length(), 1.0, 1e-12);
    }
    EXPECT_NEAR(R.det(), -1.0, 1e-12);
    // the voxel size OpenVDB reports agrees with the column lengths
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(xf->voxelSize()[a], s[a], 1e-12);
    // a shear is detected and refused with a message naming it
    const auto sheared = xformOf(Vec3d(1, 0, 0), Vec3d(0.3, 1, 0), Vec3d(0, 0, 1), Vec3d(0.0));
    EXPECT_FALSE(io::isOrthogonalAxes(*sheared));
    try {
        io::requireRepresentable(*sheared, "x.nii");
        ADD_FAILURE() << "no FileError";
    } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find("sheared"), std::string::npos) << e.what();
    }
    EXPECT_NO_THROW(io::requireRepresentable(*xf, "x.nii"));
    // withSpacing keeps directions and origin
    const auto re = io::withSpacing(*xf, Vec3d(2, 2, 2));
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(io::axisSpacing(*re)[a], 2.0, 1e-12);
        const Vec3d u = io::axisVector(*re, a) / 2.0, w = io::axisVector(*xf, a) / s[a];
        EXPECT_NEAR(u.dot(w), 1.0, 1e-12);
    }
    EXPECT_NEAR((re->indexToWorld(Vec3d(0.0)) - Vec3d(4, -5, 6)).length(), 0.0, 1e-12);
}

TEST(Stencil, EveryEstimatorHasOneTapPerDistinctOffset)
{
    const size_t expected[] = {6, 12, 26, 26}; // cd, cd4, lr4d, bspline (3x3x3 without the centre)
    const auto all = gradient::allEstimators();
    for (size_t e = 0; e < all.size(); ++e) {
        const auto taps = gradient::stencil(all[e], Vec3d(1.0, 2.0, 0.5));
        std::set<std::array<int, 3>> offsets;
        for (const auto& t : taps) {
            offsets.insert({t.offset[0], t.offset[1], t.offset[2]});
            EXPECT_GT(t.coef.length(), 0.0) << "no tap with a zero coefficient";
        }
        EXPECT_EQ(offsets.size(), taps.size()) << gradient::estimatorName(all[e]) << ": an offset is read twice";
        EXPECT_EQ(taps.size(), expected[e]) << gradient::estimatorName(all[e]);
    }
}

TEST(Gradient, LinearFieldGivesItsWorldGradientUnderRotatedFlippedAndAnisotropicTransforms)
{
    // Every estimator is exact on linear fields; the world gradient of f = a.x + b must come out
    // as a under any orthogonal-axis map. Ignoring the map (index-space gradients) would not.
    const Vec3d a(0.3, -0.7, 0.45);
    auto f = [&](const Vec3d& x) { return a.dot(x) + 2.0; };
    struct Case { const char* name; openvdb::math::Transform::Ptr xf; };
    const Vec3d k(0.2, -1.0, 0.4);
    const Case cases[] = {
        {"identity", xformOf(Vec3d(1, 0, 0), Vec3d(0, 1, 0), Vec3d(0, 0, 1), Vec3d(0.0))},
        {"x flipped (LAS)", xformOf(Vec3d(-1, 0, 0), Vec3d(0, 1, 0), Vec3d(0, 0, 1), Vec3d(10, 0, 0))},
        {"i<->j swapped (ARS)", xformOf(Vec3d(0, 1, 0), Vec3d(1, 0, 0), Vec3d(0, 0, 1), Vec3d(0.0))},
        {"rotated 90 about z", xformOf(rotZ(Vec3d(1, 0, 0), 90), rotZ(Vec3d(0, 1, 0), 90), Vec3d(0, 0, 1), Vec3d(0.0))},
        {"oblique, anisotropic, reflected",
         xformOf(rotAxis(Vec3d(0.5, 0, 0), k, 33), rotAxis(Vec3d(0, 1.5, 0), k, 33), rotAxis(Vec3d(0, 0, -2.0), k, 33), Vec3d(1, 2, 3))},
    };
    const std::vector<Coord> at{Coord(4, 4, 4), Coord(5, 3, 6), Coord(3, 6, 5)};
    for (const auto& c : cases) {
        const auto grid = sampleField(f, c.xf, {10, 10, 10});
        for (auto e : gradient::allEstimators()) {
            const auto g = gradient::estimate(*grid, *maskOf(at), std::nullopt, e);
            auto acc = g->getConstAccessor();
            for (const auto& p : at) {
                const Vec3d v(acc.getValue(p));
                // float voxel values: relative rounding ~1e-7 of |f| ~ 10, over spacings >= 0.5
                EXPECT_NEAR((v - a).length(), 0.0, 2e-4) << c.name << " " << gradient::estimatorName(e) << " got " << v;
            }
        }
    }
}

TEST(Gradient, ShearedTransformIsRefused)
{
    const auto xf = xformOf(Vec3d(1, 0, 0), Vec3d(0.5, 1, 0), Vec3d(0, 0, 1), Vec3d(0.0));
    const auto grid = sampleField([](const Vec3d& x) { return x[0]; }, xf, {6, 6, 6});
    EXPECT_THROW(gradient::estimate(*grid, *maskOf({Coord(3)}), std::nullopt, gradient::Estimator::CD), Error);
}

TEST(Gradient, ConvergenceOrderUnderRefinementInARotatedFrame)
{
    // f smooth; the error at fixed world points, at spacing h and h/2, falls as h^p:
    // p = log2(e_h / e_h/2) is about 2 for cd, lr4d and bspline, and 4 for cd4. The frame is
    // rotated and reflected, so the order holds for the world gradient.
    const Vec3d kx(0.9, 0.4, -0.6);
    auto f = [&](const Vec3d& x) { return std::sin(kx.dot(x)) + 0.5 * std::cos(0.7 * x[1] - 0.3 * x[2]); };
    auto df = [&](const Vec3d& x) {
        return kx * std::cos(kx.dot(x)) + Vec3d(0, -0.35, 0.15) * std::sin(0.7 * x[1] - 0.3 * x[2]);
    };
    const Vec3d axis(1, 1, 0.3);
    auto frame = [&](double h) {
        return xformOf(rotAxis(Vec3d(h, 0, 0), axis, 50), rotAxis(Vec3d(0, h, 0), axis, 50),
                       rotAxis(Vec3d(0, 0, -h), axis, 50), Vec3d(-1.0, 0.5, 2.0));
    };
    const double h = 0.4;
    const int n = 24;
    const std::vector<Coord> coarse{Coord(8, 9, 10), Coord(12, 12, 12), Coord(14, 10, 9), Coord(10, 14, 13)};
    std::vector<Coord> fine;
    for (const auto& c : coarse) fine.push_back(Coord(2 * c[0], 2 * c[1], 2 * c[2]));
    const auto gc = sampleField(f, frame(h), {n, n, n}), gf = sampleField(f, frame(h / 2), {2 * n, 2 * n, 2 * n});
    struct Want { gradient::Estimator e; double order; };
    for (const Want w : {Want{gradient::Estimator::CD, 2}, Want{gradient::Estimator::CD4, 4},
                         Want{gradient::Estimator::LR4D, 2}, Want{gradient::Estimator::BSPLINE, 2}}) {
        const auto ec = gradient::estimate(*gc, *maskOf(coarse), std::nullopt, w.e);
        const auto ef = gradient::estimate(*gf, *maskOf(fine), std::nullopt, w.e);
        double errC = 0, errF = 0;
        for (size_t i = 0; i < coarse.size(); ++i) {
            const Vec3d x = gc->indexToWorld(coarse[i]);
            ASSERT_NEAR((x - gf->indexToWorld(fine[i])).length(), 0.0, 1e-9);
            errC = std::max(errC, (Vec3d(ec->tree().getValue(coarse[i])) - df(x)).length());
            errF = std::max(errF, (Vec3d(ef->tree().getValue(fine[i])) - df(x)).length());
        }
        const double p = std::log2(errC / errF);
        std::printf("%-8s error %.3g (h) %.3g (h/2): order %.2f\n", gradient::estimatorName(w.e).c_str(), errC, errF, p);
        EXPECT_NEAR(p, w.order, 0.3) << gradient::estimatorName(w.e);
    }
}

TEST(Nifti, QformIsUsedWhenThereIsNoSform)
{
    const std::string dir = tst::tempDir("niftiq");
    const auto xf = xformOf(Vec3d(0, 0, 2), Vec3d(-1, 0, 0), Vec3d(0, 1.5, 0), Vec3d(5, 6, 7));
    const auto g = sampleField([](const Vec3d& x) { return 1.0 + x[0] * 0.1; }, xf, {5, 6, 7});
    io::DenseWriteOptions wo;
    wo.oriented = true;
    wo.qform = true;
    io::writeDense(dir + "/q.nii.gz", *g, CoordBBox(Coord(0), Coord(4, 5, 6)), "nii", wo);
    const auto v = io::readNifti(dir + "/q.nii.gz");
    EXPECT_EQ(v.frameSource, "qform");
    EXPECT_EQ(v.frame, io::Frame::RAS);
    for (int a = 0; a < 3; ++a) {
        const Vec3d want = io::axisVector(*xf, a), got = io::axisVector(v.density->transform(), a);
        EXPECT_NEAR((want - got).length(), 0.0, 1e-5) << "axis " << a;
    }
    EXPECT_NEAR((v.density->indexToWorld(Vec3d(0.0)) - Vec3d(5, 6, 7)).length(), 0.0, 1e-5);
}

TEST(Nifti, ShearedSformIsRefusedOnImport)
{
    const std::string dir = tst::tempDir("niftishear");
    const auto xf = xformOf(Vec3d(1, 0, 0), Vec3d(0.4, 1, 0), Vec3d(0, 0, 1), Vec3d(0.0));
    const auto g = sampleField([](const Vec3d& x) { return 1.0 + x[0]; }, xf, {5, 5, 5});
    io::DenseWriteOptions wo;
    wo.oriented = true;
    io::writeDense(dir + "/s.nii", *g, CoordBBox(Coord(0), Coord(4)), "nii", wo);
    try {
        io::importVolume(dir + "/s.nii", io::ImportOptions{});
        ADD_FAILURE() << "a sheared sform was accepted";
    } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find("sheared"), std::string::npos) << e.what();
    }
}

TEST(Nrrd, LpsSpaceIsConvertedToRas)
{
    const std::string dir = tst::tempDir("nrrdlps");
    const auto xf = xformOf(Vec3d(0, 1.2, 0), Vec3d(0.8, 0, 0), Vec3d(0, 0, -1), Vec3d(-3, 4, 5));
    const auto g = sampleField([](const Vec3d& x) { return 1.0 + x[1]; }, xf, {4, 5, 6});
    for (const std::string space : {"RAS", "LPS"}) {
        io::DenseWriteOptions wo;
        wo.oriented = true;
        wo.nrrdSpace = space;
        io::writeDense(dir + "/a" + space + ".nrrd", *g, CoordBBox(Coord(0), Coord(3, 4, 5)), "nrrd", wo);
        const auto v = io::readNrrd(dir + "/a" + space + ".nrrd");
        EXPECT_EQ(v.frame, io::Frame::RAS) << space;
        for (int k = 0; k < 6; k += 5)
            for (int i = 0; i < 4; i += 3) {
                const Vec3d want = xf->indexToWorld(Coord(i, 2, k)), got = v.density->indexToWorld(Coord(i, 2, k));
                EXPECT_NEAR((want - got).length(), 0.0, 1e-9) << space;
            }
    }
    // the text of the LPS file says LPS, with x and y negated
    std::string text;
    tst::run("zcat -f " + dir + "/aLPS.nrrd | head -c 400", &text);
    EXPECT_NE(text.find("left-posterior-superior"), std::string::npos) << text;
}

namespace {

/// A soft, lumpy blob (no symmetry an axis swap could hide behind), in world units, zero well
/// inside the box (so a .vdb, whose background is part of the field, holds the same data).
double blob(const Vec3d& x)
{
    const Vec3d c(0.3, -0.2, 0.1);
    const Vec3d d = x - c;
    const double r = std::sqrt(d[0] * d[0] * 1.0 + d[1] * d[1] * 1.6 + d[2] * d[2] * 0.7);
    const double bump = 0.25 * std::sin(2.0 * x[0] + 1.0) * std::cos(1.5 * x[1] - 0.5 * x[2]);
    return std::clamp(0.5 - 0.9 * (r - 3.0 - bump), 0.0, 1.0);
}

struct Variant {
    std::string name;
    openvdb::math::Transform::Ptr xf; ///< voxel centres coincide with the reference's
    std::array<int, 3> dims;
};

/// Reference: 20^3 at spacing 0.5 centred on the origin. Variants: the same lattice of world
/// points with the voxel axes reversed, permuted, or rotated 90 degrees in the transform.
std::vector<Variant> variants()
{
    const double h = 0.5;
    const int n = 20;
    const double o = -h * (n - 1) / 2.0, e = -o;
    return {
        {"identity", xformOf(Vec3d(h, 0, 0), Vec3d(0, h, 0), Vec3d(0, 0, h), Vec3d(o, o, o)), {n, n, n}},
        {"x reversed (LAS)", xformOf(Vec3d(-h, 0, 0), Vec3d(0, h, 0), Vec3d(0, 0, h), Vec3d(e, o, o)), {n, n, n}},
        {"i,j swapped (ARS)", xformOf(Vec3d(0, h, 0), Vec3d(h, 0, 0), Vec3d(0, 0, h), Vec3d(o, o, o)), {n, n, n}},
        {"rotated 90 about z", xformOf(Vec3d(0, h, 0), Vec3d(-h, 0, 0), Vec3d(0, 0, h), Vec3d(e, o, o)), {n, n, n}},
        {"all reversed, cyclic", xformOf(Vec3d(0, 0, -h), Vec3d(-h, 0, 0), Vec3d(0, -h, 0), Vec3d(e, e, e)), {n, n, n}},
        {"all three reversed", xformOf(Vec3d(-h, 0, 0), Vec3d(0, -h, 0), Vec3d(0, 0, -h), Vec3d(e, e, e)), {n, n, n}},
    };
}

io::Volume volumeOf(const Variant& v)
{
    io::Volume vol;
    vol.density = sampleField(blob, v.xf, v.dims);
    vol.dataBox = CoordBBox(Coord(0), Coord(v.dims[0] - 1, v.dims[1] - 1, v.dims[2] - 1));
    vol.source = v.name;
    vol.format = "mem";
    return vol;
}

render::Image renderVolume(const io::Volume& vol, shading::Model model)
{
    stack::PrepOptions po;
    po.smooth.levels = 3;
    po.smooth.filter = stack::Filter::Gaussian;
    // fixed classification and transfer function: a dense file's statistics count the empty
    // voxels of its box, a sparse .vdb's do not, and the data-driven defaults would differ
    po.classify.threshold = 0.2;
    auto st = std::make_shared<const stack::Stack>(stack::prepare(vol, po).stack);
    render::RenderOptions ro;
    ro.model = model;
    ro.levels = ro.shade.levels = model == shading::Model::Exaggerated ? 3 : 0;
    const auto tf = render::TransferFunction::preset("auto", render::ValueFrame::of(0.2, 1.0, 0.0, 1.0));
    const render::Scene scene(st, tf, ro);
    // one explicit world camera for all (the default camera depends on the frame, tested apart)
    render::CameraOptions co;
    co.width = co.height = 96;
    co.eye = glm::dvec3(22.0, 14.0, 17.0);
    co.lookat = glm::dvec3(0.0);
    co.up = glm::dvec3(0.0, 0.0, 1.0);
    return render::render(scene, render::cameraFor(scene, co), ro);
}

struct Diff { double rms = 0, max = 0; };
Diff diff(const render::Image& a, const render::Image& b)
{
    Diff d;
    for (size_t i = 0; i < a.rgba.size(); ++i) {
        const double x = std::fabs(double(a.rgba[i]) - double(b.rgba[i]));
        d.rms += x * x;
        d.max = std::max(d.max, x);
    }
    d.rms = std::sqrt(d.rms / double(a.rgba.size()));
    return d;
}

double coverage(const render::Image& a)
{
    double s = 0;
    for (size_t i = 3; i < a.rgba.size(); i += 4) s += a.rgba[i];
    return s / double(a.rgba.size() / 4);
}

} // namespace

// Tolerance: the variants hold the same values at the same world points, and trilinear
// interpolation commutes with any permutation or reversal of the axes, so the exact images are
// equal; what differs is float rounding (index coordinates of a sample, summation order), about
// 1e-6 relative, which a continuous reconstruction passes through unamplified. An index-space
// gradient (the defect) differs by RMS ~0.05 on these scenes.
constexpr double kRms = 2e-4, kMax = 5e-3;

TEST(SameWorldImage, AnyVoxelOrderFlipOrRotatedTransformRendersTheSameLitImage)
{
    const auto vs = variants();
    const auto ref = renderVolume(volumeOf(vs[0]), shading::Model::Lit);
    ASSERT_GT(coverage(ref), 0.05) << "the blob must fill part of the frame";
    for (size_t i = 1; i < vs.size(); ++i) {
        const auto d = diff(ref, renderVolume(volumeOf(vs[i]), shading::Model::Lit));
        std::printf("lit %-22s RMS %.2g max %.2g\n", vs[i].name.c_str(), d.rms, d.max);
        EXPECT_LT(d.rms, kRms) << vs[i].name;
        EXPECT_LT(d.max, kMax) << vs[i].name;
    }
}

TEST(SameWorldImage, ReversedVoxelAxesRenderTheSameExaggeratedImage)
{
    // The smoothing runs separable, masked passes along x, then y, then z, each with a symmetric
    // kernel: a reversal of any axis commutes with that, a permutation of the axes does not (the
    // passes run in another order relative to the world), so only reversals are held here.
    // The exaggerated image differs more than lit's (RMS ~1e-4 against ~1e-8): rounding in the
    // smoothing (the taps' summation order reverses with the axis) moves the levels' normals, and
    // the terms amplify that in proportion to the shade's slope, 1/2 (a_b + g a) where the
    // combination neither clips nor bends. kRms and kMax were set when that slope was 6 (a = 4,
    // a_b = 4, g = 2); they scale with it: 6.5 at the defaults a = 4, a_b = 1, g = 3.
    const auto vs = variants();
    const auto ref = renderVolume(volumeOf(vs[0]), shading::Model::Exaggerated);
    const shading::Params p;
    const double scale = std::max(1.0, 0.5 * double(p.baseExaggeration + p.detailGain * p.exaggeration) / 6.0);
    for (const size_t i : {size_t(1), size_t(5)}) {
        const auto d = diff(ref, renderVolume(volumeOf(vs[i]), shading::Model::Exaggerated));
        std::printf("exaggerated %-22s RMS %.2g max %.2g\n", vs[i].name.c_str(), d.rms, d.max);
        EXPECT_LT(d.rms, kRms * scale) << vs[i].name;
        EXPECT_LT(d.max, kMax * scale) << vs[i].name;
    }
}

TEST(SameWorldImage, EveryInputFormatRendersTheSameLitImage)
{
    // the reference variant's world image written as NIfTI (sform; qform), NRRD (RAS; LPS) and
    // .vdb, each with a different voxel order, read back through importVolume
    const std::string dir = tst::tempDir("formats");
    const auto vs = variants();
    const auto ref = renderVolume(volumeOf(vs[0]), shading::Model::Lit);
    struct File { std::string path, format; size_t variant; io::DenseWriteOptions wo; };
    std::vector<File> files;
    io::DenseWriteOptions sform, qform, ras, lps;
    sform.oriented = qform.oriented = ras.oriented = lps.oriented = true;
    qform.qform = true;
    lps.nrrdSpace = "LPS";
    files.push_back({dir + "/sform.nii.gz", "nii", 1, sform});
    files.push_back({dir + "/qform.nii", "nii", 2, qform});
    files.push_back({dir + "/ras.nrrd", "nrrd", 3, ras});
    files.push_back({dir + "/lps.nrrd", "nrrd", 4, lps});
    for (const auto& f : files) {
        const auto vol = volumeOf(vs[f.variant]);
        io::writeDense(f.path, *vol.density, *vol.dataBox, f.format, f.wo);
    }
    {
        auto vol = volumeOf(vs[3]);
        openvdb::io::File out(dir + "/rot.vdb");
        out.write({vol.density});
        out.close();
    }
    files.push_back({dir + "/rot.vdb", "vdb", 3, {}});
    for (const auto& f : files) {
        const auto vol = io::importVolume(f.path, io::ImportOptions{});
        if (f.format != "vdb") {
            EXPECT_EQ(vol.frame, io::Frame::RAS) << f.path;
        }
        const auto d = diff(ref, renderVolume(vol, shading::Model::Lit));
        std::printf("lit %-16s RMS %.2g max %.2g\n", f.path.substr(dir.size() + 1).c_str(), d.rms, d.max);
        // NIfTI stores the matrix in float: voxel centres move by ~1e-7 of the extent
        EXPECT_LT(d.rms, kRms) << f.path;
        EXPECT_LT(d.max, kMax) << f.path;
    }
}

TEST(Import, SpacingOverrideKeepsTheAxisDirectionsAndTheOrigin)
{
    const std::string dir = tst::tempDir("spacingover");
    const auto xf = xformOf(Vec3d(0, 0.5, 0), Vec3d(-0.5, 0, 0), Vec3d(0, 0, 2.0), Vec3d(3, 2, 1));
    const auto g = sampleField([](const Vec3d& x) { return 1.0 + 0.1 * x[0]; }, xf, {5, 5, 5});
    io::DenseWriteOptions wo;
    wo.oriented = true;
    io::writeDense(dir + "/a.nii", *g, CoordBBox(Coord(0), Coord(4)), "nii", wo);
    io::ImportOptions o;
    o.spacing = {1.0, 1.0, 1.0};
    o.spacingGiven = true;
    const auto v = io::importVolume(dir + "/a.nii", o);
    for (int a = 0; a < 3; ++a) {
        const Vec3d want = io::axisVector(*xf, a).unit(), got = io::axisVector(v.density->transform(), a);
        EXPECT_NEAR((want - got).length(), 0.0, 1e-6) << "axis " << a;
    }
    EXPECT_NEAR((v.density->indexToWorld(Vec3d(0.0)) - Vec3d(3, 2, 1)).length(), 0.0, 1e-6);
    EXPECT_EQ(v.frameSource, "sform with --spacing");
}

TEST(Skipping, ChangesNoPixelUnderAnObliqueAnisotropicReflectedTransform)
{
    // the occupancy tree and its jumps live in index space; the ray is mapped there, so an
    // oblique, anisotropic, reflected transform must keep skipping on and off identical
    const Vec3d k(0.3, 1.0, -0.5);
    const Variant v{"oblique", xformOf(rotAxis(Vec3d(0.5, 0, 0), k, 41), rotAxis(Vec3d(0, 0.4, 0), k, 41),
                                       rotAxis(Vec3d(0, 0, -0.6), k, 41), Vec3d(-5, -4, 6)), {24, 28, 20}};
    auto vol = volumeOf(v);
    stack::PrepOptions po;
    po.smooth.levels = 2;
    po.classify.threshold = 0.2;
    auto st = std::make_shared<const stack::Stack>(stack::prepare(vol, po).stack);
    const auto tf = render::TransferFunction::preset("auto", render::ValueFrame::of(0.2, 1.0, 0.0, 1.0));
    render::RenderOptions on, off;
    on.model = off.model = shading::Model::Lit;
    off.skip = false;
    const render::Scene a(st, tf, on), b(st, tf, off);
    for (double az : {0.0, 70.0, 200.0}) {
        render::CameraOptions co;
        co.width = co.height = 64;
        co.azimuth = az;
        const auto ia = render::render(a, render::cameraFor(a, co), on), ib = render::render(b, render::cameraFor(b, co), off);
        EXPECT_GT(coverage(ia), 0.02);
        EXPECT_EQ(diff(ia, ib).max, 0.0) << "azimuth " << az;
    }
}
