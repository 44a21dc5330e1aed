// exshade/image/frame_attributes.h — the EXR attributes of a rendered frame: what it was rendered
// with and the camera it was seen by, as the "exshade:" strings of image::ExrOptions.
// Contract: plain data in (names, numbers and world-space triples; no renderer type), one map out,
// the same for the same facts. Numbers are written with std::to_string ("%f"), the camera's
// vectors as "%.9g,%.9g,%.9g"; "level" only when set (lit and toon), the "layers.*" keys only
// with the term layers.
#pragma once
#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace exshade::image {

/// A frame's facts, as its EXR records them.
struct FrameFacts {
    std::string commandLine;
    std::string shading;          ///< the shading model's name
    std::string transferFunction; ///< the transfer function's name
    double step = 0.0, termination = 0.0, exaggeration = 0.0;
    int levels = 0;               ///< the normal levels shaded with
    std::optional<int> level;     ///< lit and toon: the level they shade with
    /// The term layers' combination (shading::combination): RGB = offset*albedo + sum_j coef_j*layer_j.
    struct Layers {
        std::string combine;      ///< the --combine mode's name
        double offset = 0.0;
        std::vector<double> coefs; ///< one a scale term (layers.coef.scale0 ..), the base coat's last
    };
    std::optional<Layers> layers; ///< with the term layers only
    std::string source;           ///< the input file
    std::string frame, frameSource; ///< the world frame ("RAS" or "none") and where it came from
    std::string view;             ///< the camera's view label
    double azimuth = 0.0, elevation = 0.0;
    std::array<double, 3> eye{}, lookat{}, up{}; ///< world space
    std::string version;          ///< exshade's version
};

/// The attributes of the frame `facts` describe, keyed as written (without the "exshade:" prefix).
std::map<std::string, std::string> frameAttributes(const FrameFacts& facts);

} // namespace exshade::image
