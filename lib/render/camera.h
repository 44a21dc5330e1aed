// exshade/render/camera.h — a pinhole or orthographic camera, in world space (GLM, double).
// Contract: pixel (x, y) with y down; ray(x + 0.5, y + 0.5) goes through the pixel's centre.
// The orbit (azimuth, elevation, distance) turns around the volume's centre about the volume's
// "up" axis; at azimuth 0 and elevation 0 the camera looks along the front axis (for +z up,
// e.g. NIfTI/RAS: from the subject's left, a lateral view; for +y up: from +z, OpenGL's front).
// The default distance frames the whole bounding sphere of the volume.
#pragma once
#include <glm/glm.hpp>
#include <optional>

namespace exshade::render {

struct CameraOptions {
    int width = 512, height = 512;
    double fov = 30.0;                 ///< vertical field of view, degrees (perspective)
    bool orthographic = false;
    double azimuth = 0.0, elevation = 15.0; ///< degrees
    std::optional<double> distance;    ///< from the look-at point, world units (default: frames all)
    std::optional<glm::dvec3> eye, lookat, up;
    void validate() const;
};

struct Ray {
    glm::dvec3 origin, dir; ///< dir unit length
};

class Camera {
public:
    /// boxMin/boxMax: the volume's world bounds; volumeUp: its up axis.
    Camera(const CameraOptions& o, const glm::dvec3& boxMin, const glm::dvec3& boxMax, const glm::dvec3& volumeUp);
    Ray ray(double px, double py) const;
    int width() const { return mW; }
    int height() const { return mH; }
    const glm::dvec3& eye() const { return mEye; }
    /// Camera-space (x right, y up, z toward the viewer) direction to world space.
    glm::dvec3 toWorld(const glm::dvec3& cameraDir) const { return cameraDir.x * mRight + cameraDir.y * mUp - cameraDir.z * mForward; }

private:
    glm::dvec3 mEye, mForward, mRight, mUp;
    double mTanHalf, mOrthoHalf;
    bool mOrtho;
    int mW, mH;
};

} // namespace exshade::render
