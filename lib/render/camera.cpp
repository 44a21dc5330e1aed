#include "render/camera.h"
#include "common/error.h"
#include <cmath>

namespace exshade::render {

namespace {
struct ViewEntry {
    View view;
    const char* name;
    glm::dvec3 toEye, up;
};
// RAS+: +x right, +y anterior, +z superior. The one table behind parsing, printing and the basis.
const ViewEntry kViews[] = {
    {View::Left, "left", {-1, 0, 0}, {0, 0, 1}},
    {View::Right, "right", {1, 0, 0}, {0, 0, 1}},
    {View::Anterior, "anterior", {0, 1, 0}, {0, 0, 1}},
    {View::Posterior, "posterior", {0, -1, 0}, {0, 0, 1}},
    {View::Superior, "superior", {0, 0, 1}, {0, 1, 0}},
    {View::Inferior, "inferior", {0, 0, -1}, {0, 1, 0}},
};
const ViewEntry& entry(View v)
{
    for (const auto& e : kViews)
        if (e.view == v) return e;
    return kViews[0];
}
} // namespace

View parseView(const std::string& name)
{
    for (const auto& e : kViews)
        if (name == e.name) return e.view;
    throw UsageError("--view: unknown view '" + name + "' (" + viewNames() + ")");
}

std::string viewName(View v) { return entry(v).name; }

std::string viewNames()
{
    std::string names;
    for (const auto& e : kViews) names += (names.empty() ? "" : "|") + std::string(e.name);
    return names;
}

std::vector<View> allViews()
{
    std::vector<View> v;
    for (const auto& e : kViews) v.push_back(e.view);
    return v;
}

glm::dvec3 viewEyeDirection(View v) { return entry(v).toEye; }
glm::dvec3 viewUp(View v) { return entry(v).up; }

void CameraOptions::validate() const
{
    if (width < 1 || height < 1 || width > 16384 || height > 16384)
        throw UsageError("--res: width and height must be in [1, 16384]");
    if (!(fov > 0.5 && fov < 170.0)) throw UsageError("--fov must be in (0.5, 170) degrees");
    if (distance && !(*distance > 0.0)) throw UsageError("--distance must be > 0");
    if (!(elevation >= -90.0 && elevation <= 90.0)) throw UsageError("--elevation must be in [-90, 90]");
    if (up && !(glm::length(*up) > 1e-12 && std::isfinite(glm::length(*up))))
        throw UsageError("--up must be a non-zero, finite vector");
    if (view && eye) throw UsageError("--view places the eye: it excludes --eye");
}

Camera::Camera(const CameraOptions& o, const glm::dvec3& boxMin, const glm::dvec3& boxMax, const glm::dvec3& volumeUp,
               bool anatomical)
    : mOrtho(o.orthographic), mW(o.width), mH(o.height)
{
    o.validate();
    if (o.view && !anatomical)
        throw UsageError("--view " + viewName(*o.view) + " names anatomy, but this volume has no anatomical frame "
                         "(only NIfTI with an sform/qform and NRRD with an anatomical space have one); "
                         "use --azimuth/--elevation or --eye/--lookat/--up");
    const glm::dvec3 centre = 0.5 * (boxMin + boxMax);
    const double radius = std::max(1e-9, 0.5 * glm::length(boxMax - boxMin));
    mTanHalf = std::tan(0.5 * o.fov * M_PI / 180.0);
    const double aspect = double(mW) / double(mH);
    // the view's basis: a named view in an anatomical frame, else the volume's up axis
    std::optional<View> view = o.view;
    if (!view && anatomical) view = View::Left;
    glm::dvec3 baseUp, front;
    if (view) {
        baseUp = viewUp(*view);
        front = viewEyeDirection(*view);
    } else {
        baseUp = glm::length(volumeUp) > 0 ? glm::normalize(volumeUp) : glm::dvec3(0, 1, 0);
        // the front axis: for +z up, -x (a left lateral view of a RAS head); otherwise +z
        front = std::fabs(baseUp.z) > 0.9 ? glm::dvec3(-1, 0, 0) : glm::dvec3(0, 0, 1);
        front = glm::normalize(front - baseUp * glm::dot(front, baseUp));
    }
    glm::dvec3 up = o.up ? glm::normalize(*o.up) : baseUp;
    glm::dvec3 target = o.lookat.value_or(centre);
    if (o.eye) {
        mEye = *o.eye;
        mViewLabel = "eye";
    } else {
        mViewLabel = view ? viewName(*view) : "orbit";
        const glm::dvec3 side = glm::cross(baseUp, front);
        const double az = o.azimuth * M_PI / 180.0, el = o.elevation * M_PI / 180.0;
        const glm::dvec3 dir = std::cos(el) * (std::cos(az) * front + std::sin(az) * side) + std::sin(el) * baseUp;
        double dist = 4.0 * radius;
        if (!o.distance && !mOrtho) {
            // the nearest distance at which all 8 box corners project inside the frame
            glm::dvec3 fu = up;
            if (std::fabs(glm::dot(dir, fu)) > 0.9999) fu = std::fabs(dir.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
            const glm::dvec3 r = glm::normalize(glm::cross(-dir, fu)), u = glm::cross(r, -dir);
            dist = 0.0;
            for (int c = 0; c < 8; ++c) {
                const glm::dvec3 p((c & 1) ? boxMax.x : boxMin.x, (c & 2) ? boxMax.y : boxMin.y, (c & 4) ? boxMax.z : boxMin.z);
                const glm::dvec3 q = p - target;
                const double depth = glm::dot(q, dir); // toward the eye
                dist = std::max(dist, depth + std::fabs(glm::dot(q, r)) / (mTanHalf * aspect) * 1.04);
                dist = std::max(dist, depth + std::fabs(glm::dot(q, u)) / mTanHalf * 1.04);
            }
        }
        if (o.distance) dist = *o.distance;
        mEye = target + dist * dir;
    }
    if (glm::length(target - mEye) < 1e-12) throw UsageError("--eye and --lookat must differ");
    mTarget = target;
    mForward = glm::normalize(target - mEye);
    if (std::fabs(glm::dot(mForward, up)) > 0.9999) {
        if (o.up) // the user's up cannot orient a view along itself
            throw UsageError("--up is parallel to the viewing direction: it cannot say which way is up");
        // looking along the automatic up (elevation +-90, or --eye/--lookat along it): pick another
        up = std::fabs(mForward.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
    }
    mRight = glm::normalize(glm::cross(mForward, up));
    mUp = glm::cross(mRight, mForward);
    mOrthoHalf = radius * 1.05 / std::min(1.0, aspect);
}

Ray Camera::ray(double px, double py) const
{
    Ray r;
    rowRays(px, py, 1, &r);
    return r;
}

void Camera::rowRays(double px0, double py, int n, Ray* out) const
{
    const double aspect = double(mW) / double(mH);
    const double sy = 1.0 - 2.0 * py / mH;
    const glm::dvec3 up = sy * mUp;
    for (int i = 0; i < n; ++i) {
        const double sx = (2.0 * (px0 + i) / mW - 1.0) * aspect;
        if (mOrtho) out[i] = {mEye + mOrthoHalf * (sx * mRight + up), mForward};
        else out[i] = {mEye, glm::normalize(mForward + mTanHalf * (sx * mRight + up))};
    }
}

} // namespace exshade::render
