// tests/bench/vtk_ground.h — VTK's camera on Colin27 (ch2bet), as bench_peers.py gives it to
// exshade-render: on +x 396 mm from the volume's centre in VTK's image coordinates, mapped through
// the NIfTI sform, up +z, 44.8 degrees. Shared by the in-process benchmarks that time that ground.
#pragma once
#include "render/camera.h"

namespace exshade::bench {

inline void useVtkGround(render::CameraOptions& co)
{
    co.eye = glm::dvec3(395.5, -16.5, 8.5);
    co.lookat = glm::dvec3(-0.5, -16.5, 8.5);
    co.up = glm::dvec3(0, 0, 1);
    co.fov = 44.8;
}

} // namespace exshade::bench
