// exshade tests: the renderer tests' shared helpers (a prepared stack, its value frame, a render,
// image differences and coverage, a small camera).
#pragma once
#include "render/renderer.h"
#include "stack/prepare.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

namespace exshade::tst {

/// A stack of `v` with every level at full resolution (as the tests compare levels voxel by
/// voxel; test_stack's compact-stack tests cover the coarsened layout).
inline stack::Stack prepStack(const io::Volume& v, int levels = 4, stack::Filter f = stack::Filter::Gaussian)
{
    stack::PrepOptions o;
    o.fullResolution = true;
    o.smooth.levels = levels;
    o.smooth.filter = f;
    return stack::prepare(v, o).stack;
}

inline render::ValueFrame frameOf(const stack::Stack& s)
{
    return render::ValueFrame::of(s.info.thresholdLo, s.info.p99, s.info.valueMin, s.info.valueMax);
}

inline render::Image renderStack(const stack::Stack& s, render::RenderOptions ro, render::CameraOptions co,
                          const render::TransferFunction* tf = nullptr, render::RenderStats* stats = nullptr)
{
    const auto t = tf ? *tf : render::TransferFunction::preset("auto", frameOf(s));
    render::Scene scene(std::make_shared<const stack::Stack>(s), t, ro);
    const render::Camera cam = render::cameraFor(scene, co);
    return render::render(scene, cam, ro, stats);
}

inline double maxDiff(const render::Image& a, const render::Image& b)
{
    double m = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) m = std::max(m, double(std::fabs(a.rgba[i] - b.rgba[i])));
    return m;
}

inline double rmsDiff(const render::Image& a, const render::Image& b)
{
    double s = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) s += double(a.rgba[i] - b.rgba[i]) * double(a.rgba[i] - b.rgba[i]);
    return std::sqrt(s / double(a.rgba.size()));
}

inline void expectFinite(const render::Image& img, const std::string& what)
{
    for (float v : img.rgba) ASSERT_TRUE(std::isfinite(v)) << what;
    for (float v : img.depth) ASSERT_TRUE(std::isfinite(v)) << what;
    for (float v : img.normal) ASSERT_TRUE(std::isfinite(v)) << what;
}

inline double coverage(const render::Image& img)
{
    double a = 0;
    for (size_t i = 3; i < img.rgba.size(); i += 4) a += img.rgba[i];
    return a / (img.rgba.size() / 4);
}

inline render::CameraOptions smallCamera(int n = 128)
{
    render::CameraOptions c;
    c.width = c.height = n;
    return c;
}


} // namespace exshade::tst
