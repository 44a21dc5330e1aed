#include "image/frame_attributes.h"
#include <cstdio>

namespace exshade::image {

namespace {

std::string vec3Text(const std::array<double, 3>& v)
{
    char b[96];
    std::snprintf(b, sizeof b, "%.9g,%.9g,%.9g", v[0], v[1], v[2]);
    return std::string(b);
}

} // namespace

std::map<std::string, std::string> frameAttributes(const FrameFacts& f)
{
    std::map<std::string, std::string> a;
    a["commandLine"] = f.commandLine;
    a["shading"] = f.shading;
    a["transferFunction"] = f.transferFunction;
    a["step"] = std::to_string(f.step);
    a["termination"] = std::to_string(f.termination);
    a["exaggeration"] = std::to_string(f.exaggeration);
    a["levels"] = std::to_string(f.levels);
    if (f.level) a["level"] = std::to_string(*f.level);
    if (f.layers) {
        a["layers.combine"] = f.layers->combine;
        a["layers.offset"] = std::to_string(f.layers->offset);
        const size_t n = f.layers->coefs.size();
        for (size_t j = 0; j < n; ++j)
            a[j + 1 < n ? "layers.coef.scale" + std::to_string(j) : std::string("layers.coef.base")] =
                std::to_string(f.layers->coefs[j]);
    }
    a["source"] = f.source;
    // the frame the picture is in: which world, which view, and the camera in it
    a["frame"] = f.frame;
    a["frameSource"] = f.frameSource;
    a["view"] = f.view;
    a["azimuth"] = std::to_string(f.azimuth);
    a["elevation"] = std::to_string(f.elevation);
    a["eye"] = vec3Text(f.eye);
    a["lookat"] = vec3Text(f.lookat);
    a["up"] = vec3Text(f.up);
    a["version"] = f.version;
    return a;
}

} // namespace exshade::image
