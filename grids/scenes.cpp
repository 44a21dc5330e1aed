#include "grids/scenes.h"
#include "common/error.h"
#include <cmath>
#include <random>

namespace exshade::grids {

using openvdb::Vec3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// smoothstep over [-w/2, w/2] of -d (inside positive): value 1 deep inside, 0 outside.
double fog(double d, double w)
{
    const double t = std::clamp(0.5 - d / w, 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}
double fogDerivative(double d, double w) // d fog / d d
{
    const double t = 0.5 - d / w;
    if (t <= 0.0 || t >= 1.0) return 0.0;
    return -6.0 * t * (1.0 - t) / w;
}

} // namespace

Scene marschnerLobb()
{
    constexpr double a = 0.25, fM = 6.0;
    Scene s;
    s.name = "marschner-lobb";
    s.value = [](const Vec3d& p) {
        const double r = std::sqrt(p.x() * p.x() + p.y() * p.y());
        const double rr = std::cos(2.0 * kPi * fM * std::cos(kPi * r / 2.0));
        return (1.0 - std::sin(kPi * p.z() / 2.0) + a * (1.0 + rr)) / (2.0 * (1.0 + a));
    };
    s.gradient = [](const Vec3d& p) {
        const double r = std::sqrt(p.x() * p.x() + p.y() * p.y());
        const double dz = -(kPi / 2.0) * std::cos(kPi * p.z() / 2.0) / (2.0 * (1.0 + a));
        if (r < 1e-12) return Vec3d(0.0, 0.0, dz);
        const double u = 2.0 * kPi * fM * std::cos(kPi * r / 2.0);
        const double dr = a * kPi * kPi * fM * std::sin(u) * std::sin(kPi * r / 2.0) / (2.0 * (1.0 + a));
        return Vec3d(dr * p.x() / r, dr * p.y() / r, dz);
    };
    return s;
}

Scene sphere(double radius, double width)
{
    Scene s;
    s.name = "sphere";
    s.value = [=](const Vec3d& p) { return fog(p.length() - radius, width); };
    s.gradient = [=](const Vec3d& p) {
        const double r = p.length();
        if (r < 1e-12) return Vec3d(0.0);
        return p * (fogDerivative(r - radius, width) / r);
    };
    return s;
}

Scene torus(double R, double r, double width)
{
    Scene s;
    s.name = "torus";
    auto dist = [=](const Vec3d& p) {
        const double q = std::sqrt(p.x() * p.x() + p.y() * p.y()) - R;
        return std::sqrt(q * q + p.z() * p.z()) - r;
    };
    s.value = [=](const Vec3d& p) { return fog(dist(p), width); };
    s.gradient = [=](const Vec3d& p) {
        const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
        if (rho < 1e-12) return Vec3d(0.0);
        const double q = rho - R;
        const double len = std::sqrt(q * q + p.z() * p.z());
        if (len < 1e-12) return Vec3d(0.0);
        const Vec3d dd(q / len * p.x() / rho, q / len * p.y() / rho, p.z() / len);
        return dd * fogDerivative(len - r, width);
    };
    return s;
}

Scene plateau()
{
    Scene s;
    s.name = "plateau";
    // rounded box: distance to a box of half size 0.4 rounded by 0.2
    auto dist = [](const Vec3d& p) {
        const Vec3d q(std::max(std::fabs(p.x()) - 0.4, 0.0), std::max(std::fabs(p.y()) - 0.4, 0.0),
                      std::max(std::fabs(p.z()) - 0.4, 0.0));
        return q.length() - 0.2;
    };
    s.value = [=](const Vec3d& p) { return fog(dist(p), 0.2); };
    return s;
}

Scene thinShell(double radius, double thickness)
{
    Scene s;
    s.name = "thin-shell";
    s.value = [=](const Vec3d& p) {
        const double d = (p.length() - radius) / (0.5 * thickness);
        return std::exp(-0.5 * d * d);
    };
    s.gradient = [=](const Vec3d& p) {
        const double r = p.length();
        if (r < 1e-12) return Vec3d(0.0);
        const double h = 0.5 * thickness, d = (r - radius) / h;
        return p * (-d / h * std::exp(-0.5 * d * d) / r);
    };
    return s;
}

Scene sheet(double thickness)
{
    Scene s;
    s.name = "sheet";
    s.value = [=](const Vec3d& p) {
        const double d = p.z() / (0.5 * thickness);
        const double edge = fog(std::max(std::fabs(p.x()), std::fabs(p.y())) - 0.7, 0.1);
        return std::exp(-0.5 * d * d) * edge;
    };
    return s;
}

Scene ramp()
{
    Scene s;
    s.name = "ramp";
    s.value = [](const Vec3d& p) { return 0.5 + 0.5 * p.y(); };
    s.gradient = [](const Vec3d&) { return Vec3d(0.0, 0.5, 0.0); };
    return s;
}

Scene cube(double halfSize, double width)
{
    Scene s;
    s.name = "cube";
    s.value = [=](const Vec3d& p) {
        const double d = std::max({std::fabs(p.x()), std::fabs(p.y()), std::fabs(p.z())}) - halfSize;
        return fog(d, width);
    };
    return s;
}

Scene step(double width)
{
    Scene s;
    s.name = "step";
    s.value = [=](const Vec3d& p) { return fog(-(p.x() - 0.05 * std::sin(3.0 * kPi * p.y())), width) * fog(p.length() - 0.9, 0.1); };
    return s;
}

io::Volume sample(const Scene& scene, const std::array<int, 3>& n, double noise, unsigned seed)
{
    for (int d : n)
        if (d < 2) throw UsageError("scene size must be at least 2 voxels per axis");
    const Vec3d h((scene.hi.x() - scene.lo.x()) / (n[0] - 1), (scene.hi.y() - scene.lo.y()) / (n[1] - 1),
                  (scene.hi.z() - scene.lo.z()) / (n[2] - 1));
    std::vector<float> v(size_t(n[0]) * n[1] * n[2]);
    double vmin = INFINITY, vmax = -INFINITY;
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) {
                const double x = scene.value(Vec3d(scene.lo.x() + i * h.x(), scene.lo.y() + j * h.y(), scene.lo.z() + k * h.z()));
                v[(size_t(k) * n[1] + j) * n[0] + i] = float(x);
                vmin = std::min(vmin, x);
                vmax = std::max(vmax, x);
            }
    if (noise > 0.0) {
        std::mt19937 rng(seed);
        std::normal_distribution<double> g(0.0, noise * (vmax - vmin));
        for (float& x : v) x = float(x + g(rng));
    }
    auto grid = io::gridFromDense(v.data(), n, {h.x(), h.y(), h.z()}, scene.name);
    auto xf = io::spacingTransform(h.x(), h.y(), h.z());
    xf->postTranslate(scene.lo);
    grid->setTransform(xf);
    io::Volume vol;
    vol.density = grid;
    vol.dataBox = openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(n[0] - 1, n[1] - 1, n[2] - 1));
    vol.source = scene.name;
    vol.format = "scene";
    return vol;
}

io::Volume sparseBlobs(int n)
{
    if (n < 32) throw UsageError("sparse scene needs at least 32 voxels per axis");
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    auto acc = grid->getAccessor();
    // five blobs at fixed relative positions, radius n/24 (about 21 voxels at 512)
    const double centres[5][3] = {{0.25, 0.3, 0.4}, {0.7, 0.25, 0.6}, {0.5, 0.7, 0.3}, {0.3, 0.75, 0.75}, {0.75, 0.7, 0.8}};
    const double radius = n / 24.0, width = 3.0;
    for (const auto& c : centres) {
        const Vec3d ctr(c[0] * n, c[1] * n, c[2] * n);
        const int r = int(std::ceil(radius + width));
        for (int k = -r; k <= r; ++k)
            for (int j = -r; j <= r; ++j)
                for (int i = -r; i <= r; ++i) {
                    const openvdb::Coord ijk(int(ctr.x()) + i, int(ctr.y()) + j, int(ctr.z()) + k);
                    const double d = (ijk.asVec3d() - ctr).length() - radius;
                    // a little surface relief so the shading has detail to show
                    const double relief = 1.0 * std::sin(0.5 * ijk.x()) * std::sin(0.5 * ijk.y());
                    const double v = fog(d + relief, width);
                    if (v > 0.0) acc.setValue(ijk, std::max(acc.getValue(ijk), float(v)));
                }
    }
    // the box corners, so the volume's bounds are the whole n^3 box as in a scan
    acc.setValueOn(openvdb::Coord(0), 0.0f);
    acc.setValueOn(openvdb::Coord(n - 1), 0.0f);
    io::Volume vol;
    vol.density = grid;
    vol.source = "sparse-blobs";
    vol.format = "scene";
    return vol;
}

std::vector<std::string> sceneNames()
{
    return {"marschner-lobb", "sphere", "torus", "plateau", "thin-shell", "sheet", "ramp", "cube", "step"};
}

Scene sceneByName(const std::string& name)
{
    if (name == "marschner-lobb") return marschnerLobb();
    if (name == "sphere") return sphere();
    if (name == "torus") return torus();
    if (name == "plateau") return plateau();
    if (name == "thin-shell") return thinShell(0.6, 0.04);
    if (name == "sheet") return sheet(0.04);
    if (name == "ramp") return ramp();
    if (name == "cube") return cube();
    if (name == "step") return step();
    throw UsageError("unknown scene '" + name + "'");
}

} // namespace exshade::grids
