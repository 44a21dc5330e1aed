// exshade/render/camera.h — a pinhole or orthographic camera, in world space (GLM, double).
// Contract: pixel (x, y) with y down; ray(x + 0.5, y + 0.5) goes through the pixel's centre.
// The orbit (azimuth, elevation, distance) turns around the volume's centre about the view's
// up axis, starting from the view's eye direction (docs/FRAMES.md):
//   - in an anatomical (RAS+) frame, a named view (--view left|right|anterior|posterior|superior|
//     inferior) fixes the eye direction and up in world terms; the default is `left` (a left
//     lateral view, superior up), so the same options frame the same anatomy whatever the file's
//     voxel order;
//   - without one, up is the volume's up axis and the eye starts on the front axis (for +z up:
//     -x; otherwise +z, OpenGL's front); a named view is a UsageError.
// An explicit --up must be non-zero and not parallel to the viewing direction (UsageError).
// The default distance frames the whole bounding box of the volume.
#pragma once
#include <glm/glm.hpp>
#include <optional>
#include <string>
#include <vector>

namespace exshade::render {

/// Views named in anatomical (RAS+) terms: the side of the subject the eye looks from.
enum class View { Left, Right, Anterior, Posterior, Superior, Inferior };
View parseView(const std::string& name); ///< left|right|anterior|posterior|superior|inferior; UsageError
std::string viewName(View v);
std::string viewNames(); ///< "left|right|...", for --help
std::vector<View> allViews();
/// RAS+ direction from the subject toward the eye, and the world up of the view (superior for
/// the four side views; anterior for superior and inferior views, so the nose points up).
glm::dvec3 viewEyeDirection(View v);
glm::dvec3 viewUp(View v);

struct CameraOptions {
    int width = 512, height = 512;
    double fov = 30.0;                 ///< vertical field of view, degrees (perspective)
    bool orthographic = false;
    double azimuth = 0.0, elevation = 15.0; ///< degrees
    std::optional<double> distance;    ///< from the look-at point, world units (default: frames all)
    std::optional<glm::dvec3> eye, lookat, up;
    std::optional<View> view;          ///< anatomical frames only (default there: left)
    void validate() const;
};

struct Ray {
    glm::dvec3 origin, dir; ///< dir unit length
};

class Camera {
public:
    /// boxMin/boxMax: the volume's world bounds; volumeUp: its up axis (used without an
    /// anatomical frame); anatomical: world is RAS+, so views have names.
    Camera(const CameraOptions& o, const glm::dvec3& boxMin, const glm::dvec3& boxMax, const glm::dvec3& volumeUp,
           bool anatomical = false);
    /// The ray through pixel position (px, py) (rowRays of one).
    Ray ray(double px, double py) const;
    /// The rays through n pixel positions of one image row, out[i] = ray(px0 + i, py) (the row's
    /// terms are computed once).
    void rowRays(double px0, double py, int n, Ray* out) const;
    int width() const { return mW; }
    int height() const { return mH; }
    const glm::dvec3& eye() const { return mEye; }
    const glm::dvec3& forward() const { return mForward; }
    const glm::dvec3& up() const { return mUp; }
    const glm::dvec3& lookat() const { return mTarget; }
    /// What framed the camera: a view's name ("left", ...), "orbit" (no anatomical frame) or "eye".
    const std::string& viewLabel() const { return mViewLabel; }
    /// Camera-space (x right, y up, z toward the viewer) direction to world space.
    glm::dvec3 toWorld(const glm::dvec3& cameraDir) const { return cameraDir.x * mRight + cameraDir.y * mUp - cameraDir.z * mForward; }

private:
    glm::dvec3 mEye, mForward, mRight, mUp, mTarget;
    std::string mViewLabel;
    double mTanHalf, mOrthoHalf;
    bool mOrtho;
    int mW, mH;
};

} // namespace exshade::render
