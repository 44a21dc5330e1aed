#include "render/scene/transfer_function.h"
#include "common/error.h"
#include <nlohmann/json.hpp>
#include <algorithm>
#include <cstdio>
#include <cmath>
#include <fstream>

namespace exshade::render {

TransferFunction::TransferFunction(std::vector<ControlPoint> points, std::string name)
    : mPoints(std::move(points)), mName(std::move(name))
{
    if (mPoints.empty()) throw UsageError("transfer function '" + mName + "' has no control points");
    std::stable_sort(mPoints.begin(), mPoints.end(), [](const auto& a, const auto& b) { return a.x < b.x; });
    for (const auto& p : mPoints) {
        for (float c : {p.r, p.g, p.b, p.a})
            if (!(std::isfinite(c) && c >= 0.0f && c <= 1.0f))
                throw UsageError("transfer function '" + mName + "': colour and opacity must lie in [0, 1]");
        // the renderer bakes the function into a float table: every value, and the range, must fit
        if (!(std::fabs(p.x) <= kMaxValue)) {
            char v[32];
            std::snprintf(v, sizeof v, "%g", p.x);
            throw UsageError("transfer function '" + mName + "': control point value " + v + " is not a number in [-1e30, 1e30]");
        }
    }
}

std::array<float, 4> TransferFunction::evaluate(double v) const
{
    const auto& P = mPoints;
    auto rgba = [](const ControlPoint& p) { return std::array<float, 4>{p.r, p.g, p.b, p.a}; };
    if (v <= P.front().x) return rgba(P.front());
    if (v >= P.back().x) return rgba(P.back());
    auto hi = std::upper_bound(P.begin(), P.end(), v, [](double x, const ControlPoint& p) { return x < p.x; });
    const auto& b = *hi;
    const auto& a = *(hi - 1);
    const double t = b.x > a.x ? (v - a.x) / (b.x - a.x) : 1.0;
    return {float(a.r + t * (b.r - a.r)), float(a.g + t * (b.g - a.g)), float(a.b + t * (b.b - a.b)),
            float(a.a + t * (b.a - a.a))};
}

bool TransferFunction::anyVisible(double a, double b) const
{
    if (a > b) std::swap(a, b);
    if (evaluate(a)[3] > 0.0f || evaluate(b)[3] > 0.0f) return true;
    for (const auto& p : mPoints)
        if (p.x > a && p.x < b && p.a > 0.0f) return true;
    return false;
}

double TransferFunction::firstVisible() const
{
    const auto& P = mPoints;
    if (P.front().a > 0.0f) return -INFINITY;
    for (size_t i = 1; i < P.size(); ++i)
        if (P[i].a > 0.0f) return P[i - 1].x;
    return INFINITY;
}

double TransferFunction::lastVisible() const
{
    const auto& P = mPoints;
    if (P.back().a > 0.0f) return INFINITY;
    for (size_t i = P.size() - 1; i-- > 0;)
        if (P[i].a > 0.0f) return P[i + 1].x;
    return -INFINITY;
}

ValueFrame ValueFrame::of(double thresholdLo, double p99, double valueMin, double valueMax)
{
    ValueFrame f;
    f.lo = thresholdLo;
    f.hi = p99 > thresholdLo ? p99 : valueMax;
    f.min = valueMin;
    f.max = valueMax;
    return f;
}

TransferFunction TransferFunction::fromArgument(const std::string& arg, const ValueFrame& frame)
{
    for (const auto& n : presetNames())
        if (n == arg) return preset(arg, frame);
    return fromFile(arg, frame);
}

std::vector<std::string> TransferFunction::presetNames() { return {"auto", "ct-bone", "ct-soft", "mri-brain", "fog"}; }

TransferFunction TransferFunction::preset(const std::string& name, const ValueFrame& f)
{
    auto rel = [&](double u) { return f.lo + u * (f.hi - f.lo); };
    if (name == "auto") return preset(f.min < -500.0 ? "ct-bone" : "mri-brain", f);
    if (name == "ct-bone") // Hounsfield: bone from ~200 HU
        return TransferFunction({{150, 0.90f, 0.85f, 0.75f, 0.0f}, {300, 0.95f, 0.90f, 0.80f, 0.6f},
                                 {700, 1.0f, 0.97f, 0.92f, 0.95f}, {3000, 1.0f, 1.0f, 1.0f, 1.0f}}, name);
    if (name == "ct-soft") // skin and soft tissue faint, bone opaque
        return TransferFunction({{-700, 0.85f, 0.60f, 0.50f, 0.0f}, {-400, 0.90f, 0.65f, 0.55f, 0.08f},
                                 {-100, 0.90f, 0.70f, 0.60f, 0.08f}, {150, 0.95f, 0.85f, 0.75f, 0.1f},
                                 {400, 1.0f, 0.95f, 0.85f, 0.9f}, {3000, 1.0f, 1.0f, 1.0f, 1.0f}}, name);
    if (name == "mri-brain") // relative: opaque from a little above the visibility threshold
        return TransferFunction({{rel(0.0), 0.85f, 0.78f, 0.72f, 0.0f}, {rel(0.15), 0.92f, 0.86f, 0.80f, 0.6f},
                                 {rel(0.35), 0.96f, 0.92f, 0.86f, 0.95f}, {rel(1.0), 1.0f, 0.98f, 0.94f, 1.0f}}, name);
    if (name == "fog")
        return TransferFunction({{rel(0.0), 1, 1, 1, 0.0f}, {rel(1.0), 1, 1, 1, 0.08f}}, name);
    throw UsageError("--tf: unknown preset '" + name + "' (auto|ct-bone|ct-soft|mri-brain|fog, or a .json file)");
}

TransferFunction TransferFunction::fromFile(const std::string& path, const ValueFrame& frame)
{
    std::ifstream in(path);
    if (!in) throw FileError(path, "cannot open transfer function");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
        std::string what = e.what();
        const auto pos = what.find("] ");
        throw FileError(path, "malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
    }
    auto number = [&](const nlohmann::json& v, const char* what) {
        if (!v.is_number()) throw FileError(path, std::string("expected a number for ") + what);
        return v.get<double>();
    };
    std::vector<ControlPoint> pts;
    try {
        if (j.is_array()) {
            // ParaView colour map: the first entry with RGBPoints
            const nlohmann::json* cm = nullptr;
            for (const auto& e : j)
                if (e.is_object() && e.contains("RGBPoints")) { cm = &e; break; }
            if (!cm) throw FileError(path, "no colour map with RGBPoints");
            const auto& rgb = (*cm)["RGBPoints"];
            if (!rgb.is_array() || rgb.size() < 8 || rgb.size() % 4)
                throw FileError(path, "RGBPoints must hold 4 numbers per point, at least 2 points");
            std::vector<std::pair<double, double>> opacity;
            if (cm->contains("Points")) {
                const auto& op = (*cm)["Points"];
                if (!op.is_array() || op.size() % 4) throw FileError(path, "Points must hold 4 numbers per point");
                for (size_t i = 0; i < op.size(); i += 4)
                    opacity.push_back({number(op[i], "Points x"), number(op[i + 1], "Points opacity")});
            }
            const double x0 = number(rgb[0], "RGBPoints x"), x1 = number(rgb[rgb.size() - 4], "RGBPoints x");
            for (size_t i = 0; i < rgb.size(); i += 4) {
                const double x = number(rgb[i], "RGBPoints x");
                double a = x1 > x0 ? (x - x0) / (x1 - x0) : 1.0; // ParaView's default ramp
                if (!opacity.empty()) {
                    TransferFunction op([&] {
                        std::vector<ControlPoint> v;
                        for (auto& [ox, oa] : opacity) v.push_back({ox, 0, 0, 0, float(oa)});
                        return v;
                    }(), "opacity");
                    a = op.evaluate(x)[3];
                }
                pts.push_back({x, float(number(rgb[i + 1], "r")), float(number(rgb[i + 2], "g")),
                               float(number(rgb[i + 3], "b")), float(a)});
            }
        } else if (j.is_object()) {
            if (j.contains("space") && !j["space"].is_string())
                throw FileError(path, "\"space\" must be the string \"value\" or \"normalized\"");
            const std::string space = j.contains("space") ? j["space"].get<std::string>() : "value";
            if (space != "value" && space != "normalized")
                throw FileError(path, "\"space\" must be \"value\" or \"normalized\", not \"" + space + "\"");
            if (!j.contains("points") || !j["points"].is_array() || j["points"].size() < 1)
                throw FileError(path, "needs \"points\": [[x, r, g, b, a], ...]");
            for (const auto& p : j["points"]) {
                if (!p.is_array() || p.size() != 5) throw FileError(path, "each point must be [x, r, g, b, a]");
                double x = number(p[0], "x");
                if (space == "normalized") x = frame.lo + x * (frame.hi - frame.lo);
                pts.push_back({x, float(number(p[1], "r")), float(number(p[2], "g")), float(number(p[3], "b")),
                               float(number(p[4], "a"))});
            }
        } else {
            throw FileError(path, "expected a JSON object or a ParaView colour-map array");
        }
        return TransferFunction(std::move(pts), path);
    } catch (const UsageError& e) {
        throw FileError(path, e.what());
    } catch (const nlohmann::json::exception& e) {
        // every shape is checked above; this only keeps a missed one a clean, named refusal
        std::string what = e.what();
        const auto pos = what.find("] ");
        throw FileError(path, "unexpected JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
    }
}

TransferTable::TransferTable(const TransferFunction& tf, double stepRatio, int n) : size(n), last(float(n - 1))
{
    const auto& P = tf.points();
    double lo = P.front().x, hi = P.back().x;
    if (!(hi > lo)) hi = lo + 1.0;
    this->lo = float(lo);
    // points closer than a float can resolve (|x| <= 1e30, TransferFunction): a step at lo
    scale = float(std::min((n - 1) / (hi - lo), 1e30));
    rgba.resize(n);
    for (int i = 0; i < n; ++i) {
        auto c = tf.evaluate(lo + (hi - lo) * i / (n - 1));
        c[3] = c[3] >= 1.0f ? 1.0f : float(1.0 - std::pow(1.0 - double(c[3]), stepRatio));
        rgba[i] = c;
    }
    rgba.resize(n + 1);
    rgba[n] = rgba[n - 1]; // operator() reads entry i + 1 unchecked
    visiblePrefix.assign(n + 1, 0);
    for (int i = 0; i < n; ++i) visiblePrefix[i + 1] = visiblePrefix[i] + (rgba[i][3] > 0.0f ? 1 : 0);
}

} // namespace exshade::render
