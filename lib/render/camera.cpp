#include "render/camera.h"
#include "common/error.h"
#include <cmath>

namespace exshade::render {

void CameraOptions::validate() const
{
    if (width < 1 || height < 1 || width > 16384 || height > 16384)
        throw UsageError("--res: width and height must be in [1, 16384]");
    if (!(fov > 0.5 && fov < 170.0)) throw UsageError("--fov must be in (0.5, 170) degrees");
    if (distance && !(*distance > 0.0)) throw UsageError("--distance must be > 0");
    if (!(elevation >= -90.0 && elevation <= 90.0)) throw UsageError("--elevation must be in [-90, 90]");
}

Camera::Camera(const CameraOptions& o, const glm::dvec3& boxMin, const glm::dvec3& boxMax, const glm::dvec3& volumeUp)
    : mOrtho(o.orthographic), mW(o.width), mH(o.height)
{
    o.validate();
    const glm::dvec3 centre = 0.5 * (boxMin + boxMax);
    const double radius = std::max(1e-9, 0.5 * glm::length(boxMax - boxMin));
    mTanHalf = std::tan(0.5 * o.fov * M_PI / 180.0);
    const double aspect = double(mW) / double(mH);
    glm::dvec3 up = glm::normalize(o.up.value_or(volumeUp));
    glm::dvec3 target = o.lookat.value_or(centre);
    if (o.eye) {
        mEye = *o.eye;
    } else {
        // the front axis: for +z up, -x (a left lateral view of a RAS head); otherwise +z
        glm::dvec3 front = std::fabs(up.z) > 0.9 ? glm::dvec3(-1, 0, 0) : glm::dvec3(0, 0, 1);
        front = glm::normalize(front - up * glm::dot(front, up));
        const glm::dvec3 side = glm::cross(up, front);
        const double az = o.azimuth * M_PI / 180.0, el = o.elevation * M_PI / 180.0;
        const glm::dvec3 dir = std::cos(el) * (std::cos(az) * front + std::sin(az) * side) + std::sin(el) * up;
        double dist = 4.0 * radius;
        if (!o.distance && !mOrtho) {
            // the nearest distance at which all 8 box corners project inside the frame
            const glm::dvec3 r = glm::normalize(glm::cross(-dir, up)), u = glm::cross(r, -dir);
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
    mForward = glm::normalize(target - mEye);
    if (std::fabs(glm::dot(mForward, up)) > 0.9999) // looking along up: pick another up
        up = std::fabs(mForward.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
    mRight = glm::normalize(glm::cross(mForward, up));
    mUp = glm::cross(mRight, mForward);
    mOrthoHalf = radius * 1.05 / std::min(1.0, aspect);
}

Ray Camera::ray(double px, double py) const
{
    const double aspect = double(mW) / double(mH);
    const double sx = (2.0 * px / mW - 1.0) * aspect, sy = 1.0 - 2.0 * py / mH;
    if (mOrtho) {
        return {mEye + mOrthoHalf * (sx * mRight + sy * mUp), mForward};
    }
    return {mEye, glm::normalize(mForward + mTanHalf * (sx * mRight + sy * mUp))};
}

} // namespace exshade::render
