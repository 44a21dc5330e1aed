// bench_look: how well each shading model and each exaggerated-shading setting shows form and
// detail *as shading* (image/look.h), on stacks a user would bring, from several views. For every
// stack and view it renders the view unshaded (the effective shade's denominator), lit, toon and
// exaggerated shading over a grid of the parameters that set the look, at 512^2 with the default
// transfer function, and writes one CSV row per image: the statistics and their comparison with
// lit shading of the same stack and view.
// Usage: bench_look OUT.csv NAME=STACK.vdb[:TF[:VIEWS]] [NAME=...] [--quick] [--only TEXT]
// --only TEXT[|TEXT...] keeps the default and the grid's settings whose label contains one of the texts.
// TF is the transfer function for that stack (a preset name or a file, as exshade-render's --tf
// takes; default auto); VIEWS a '+'-separated list of named views (exshade-render's --view, at
// elevation 0) and orbit angles (--azimuth, at the default elevation); default: left+right+
// superior+posterior in an anatomical frame, else 0+-45+90+180. With either, the stack's path must
// hold no ':'.
// (scripts/look.sh prepares the stacks and runs it; docs/LOOK.md reads the CSV.)
#include "common/error.h"
#include "common/parse.h"
#include "image/image_io.h"
#include "image/look.h"
#include "render/renderer.h"
#include "stack/stack_file.h"
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

using namespace exshade;

namespace {

struct Setting {
    float a, ab, kb, gain, ambient;
    shading::WeightScheme scheme;
    bool normLight;
    shading::Combine combine;
    std::string label() const
    {
        std::ostringstream s;
        s << "a=" << a << " ab=" << ab << " kb=" << kb << " g=" << gain << " amb=" << ambient << " "
          << shading::weightSchemeName(scheme) << (normLight ? " unit-light " : " raw-light ") << shading::combineName(combine);
        return s.str();
    }
};

std::vector<Setting> settings(bool quick)
{
    using shading::Combine;
    using shading::WeightScheme;
    std::vector<Setting> out;
    const shading::Params def;
    // the default first
    out.push_back({def.exaggeration, def.baseExaggeration, def.baseWeight, def.detailGain, def.ambient,
                   shading::kDefaultWeightScheme, def.normalizeLight, def.combine});
    if (quick) return out;
    // the earlier default (a = 10, g = 3, k_i ~ sigma, the sum clamped), and the clamped sum at lower g
    out.push_back({10, 1, 1, 3, 0, WeightScheme::Sigma, false, Combine::Clamp});
    for (auto scheme : {WeightScheme::Constant, WeightScheme::Sigma})
        for (float g : {0.5f, 1.0f}) out.push_back({10, 1, 1, g, 0, scheme, false, Combine::Clamp});
    // the sum bent softly toward the bounds: gains a and g, the weight schemes
    for (float a : {6.0f, 10.0f})
        for (float g : {1.0f, 1.5f, 2.0f, 2.5f})
            for (auto scheme : {WeightScheme::Constant, WeightScheme::Sigma, WeightScheme::InvSigma})
                out.push_back({a, 1, 1, g, 0, scheme, false, Combine::Soft});
    for (float a : {4.0f, 8.0f})
        for (float g : {1.5f, 2.0f, 3.0f})
            if (a != def.exaggeration || g != def.detailGain) // the default is the first row
                out.push_back({a, 1, 1, g, 0, WeightScheme::Constant, false, Combine::Soft});
    // eq. 3's hat: the projected light at unit length
    for (float g : {1.5f, 2.0f}) out.push_back({6, 1, 1, g, 0, WeightScheme::Constant, true, Combine::Soft});
    // the normalized sum (Rusinkiewicz et al.'s weighted mean of the terms)
    for (float a : {6.0f, 10.0f})
        for (float g : {1.0f, 3.0f}) out.push_back({a, 1, 1, g, 0, WeightScheme::Constant, false, Combine::Normalize});
    // an ambient floor at the default
    Setting s = out.front();
    s.ambient = 0.1f;
    out.push_back(s);
    return out;
}

struct View {
    std::string label;
    render::CameraOptions camera;
};

std::vector<View> parseViews(const std::string& spec)
{
    std::vector<View> out;
    for (size_t from = 0;;) {
        const auto plus = spec.find('+', from);
        const std::string v = spec.substr(from, plus == std::string::npos ? std::string::npos : plus - from);
        View view{v, {}};
        if (!v.empty() && (std::isdigit(static_cast<unsigned char>(v[0])) || v[0] == '-')) {
            view.camera.azimuth = parseDouble("azimuth", v, -3600, 3600);
            view.label = "az" + v;
        } else {
            view.camera.view = render::parseView(v);
            view.camera.elevation = 0.0;
        }
        out.push_back(view);
        if (plus == std::string::npos) break;
        from = plus + 1;
    }
    return out;
}

void row(std::ofstream& csv, const std::string& volume, const std::string& view, const std::string& model,
         const std::string& label, const image::LookStats& s, const image::LookStats& lit, double seconds)
{
    csv << volume << "," << view << "," << model << ",\"" << label << "\"," << s.detail << "," << s.grain << "," << s.spread
        << "," << s.black << "," << s.dark << "," << s.white << "," << image::formCorrelation(s, lit) << ","
        << s.detail / std::max(lit.detail, 1e-12) << "," << s.grain / std::max(s.detail, 1e-12) << ","
        << s.spread / std::max(lit.spread, 1e-12) << "," << s.white - lit.white << "," << seconds << "\n";
}

} // namespace

int main(int argc, char** argv)
{
    try {
        openvdb::initialize();
        if (argc < 3) throw UsageError("usage: bench_look OUT.csv NAME=STACK.vdb[:TF[:VIEWS]] ... [--quick] [--only TEXT]");
        bool quick = false;
        std::string only;
        struct Input { std::string name, path, tf, views; };
        std::vector<Input> inputs;
        for (int i = 2; i < argc; ++i) {
            const std::string a = argv[i];
            if (a == "--quick") { quick = true; continue; }
            if (a == "--only") {
                if (++i >= argc) throw UsageError("--only needs a text");
                only = argv[i];
                continue;
            }
            const auto eq = a.find('=');
            if (eq == std::string::npos) throw UsageError("inputs are NAME=STACK.vdb[:TF[:VIEWS]], not '" + a + "'");
            std::vector<std::string> parts;
            for (size_t from = eq + 1;;) {
                const auto colon = a.find(':', from);
                parts.push_back(a.substr(from, colon == std::string::npos ? std::string::npos : colon - from));
                if (colon == std::string::npos) break;
                from = colon + 1;
            }
            if (parts.size() > 3) throw UsageError("more than NAME=STACK.vdb:TF:VIEWS in '" + a + "'");
            Input in{a.substr(0, eq), parts[0], parts.size() > 1 ? parts[1] : "auto", parts.size() > 2 ? parts[2] : ""};
            if (in.tf.empty()) throw UsageError("an empty transfer function after ':' in '" + a + "'");
            inputs.push_back(in);
        }
        std::ofstream csv(argv[1]);
        csv << "volume,view,model,setting,detail,grain,spread,black,dark,white,form_corr,detail_vs_lit,grain_vs_detail,"
               "spread_vs_lit,white_vs_lit,seconds\n";
        auto all = settings(quick);
        if (!only.empty()) {
            std::vector<std::string> texts; // TEXT|TEXT|...: any of them
            for (size_t from = 0;;) {
                const auto bar = only.find('|', from);
                texts.push_back(only.substr(from, bar == std::string::npos ? std::string::npos : bar - from));
                if (bar == std::string::npos) break;
                from = bar + 1;
            }
            all.erase(std::remove_if(all.begin() + 1, all.end(),
                                     [&](const Setting& s) {
                                         for (const auto& t : texts)
                                             if (s.label().find(t) != std::string::npos) return false;
                                         return true;
                                     }),
                      all.end());
        }
        for (const auto& in : inputs) {
            const auto shared = std::make_shared<const stack::Stack>(stack::readStack(in.path));
            const auto& st = *shared;
            const auto tf = render::TransferFunction::fromArgument(
                in.tf, render::ValueFrame::of(st.info.thresholdLo, st.info.p99, st.info.valueMin, st.info.valueMax));
            auto sceneFor = [&](shading::Model m) {
                render::RenderOptions o;
                o.model = m;
                return render::Scene(shared, tf, o);
            };
            render::Scene plain = sceneFor(shading::Model::None), lighted = sceneFor(shading::Model::Lit),
                          exag = sceneFor(shading::Model::Exaggerated);
            const bool anatomical = st.info.frame == "RAS";
            const auto views = parseViews(!in.views.empty() ? in.views : anatomical ? "left+right+superior+posterior" : "0+-45+90+180");
            for (const auto& view : views) {
                const render::Camera cam = render::cameraFor(exag, view.camera);
                const std::string& vl = view.label;
                double sec = 0;
                auto draw = [&](render::Scene& sc, render::RenderOptions o) {
                    o.normalLayer = o.depthLayer = false;
                    render::RenderStats rs;
                    auto img = render::render(sc, cam, o, &rs);
                    sec = rs.seconds;
                    return img;
                };
                render::RenderOptions no, lo;
                no.model = shading::Model::None;
                lo.model = shading::Model::Lit;
                const auto unshaded = draw(plain, no);
                const auto lit = image::lookStats(draw(lighted, lo), unshaded);
                row(csv, in.name, vl, "lit", "", lit, lit, sec);
                std::printf("%-12s %-10s lit: detail %.4f grain %.4f spread %.4f black %.3f white %.3f (tf %s)\n", in.name.c_str(),
                            vl.c_str(), lit.detail, lit.grain, lit.spread, lit.black, lit.white, tf.name().c_str());
                for (float a : {4.0f, 10.0f}) {
                    render::RenderOptions to;
                    to.model = shading::Model::Toon;
                    to.shade.exaggeration = a;
                    const auto s = image::lookStats(draw(lighted, to), unshaded);
                    row(csv, in.name, vl, "toon", "a=" + std::to_string(int(a)), s, lit, sec);
                }
                for (const auto& s : all) {
                    render::RenderOptions eo;
                    eo.model = shading::Model::Exaggerated;
                    eo.shade.exaggeration = s.a;
                    eo.shade.baseExaggeration = s.ab;
                    eo.shade.baseWeight = s.kb;
                    eo.shade.detailGain = s.gain;
                    eo.shade.ambient = s.ambient;
                    eo.shade.normalizeLight = s.normLight;
                    eo.shade.combine = s.combine;
                    eo.levels = eo.shade.levels = int(st.levels.size());
                    eo.shade.weights = shading::schemeWeights(s.scheme, st.info.levelSigmas, eo.shade.levels);
                    const auto r = image::lookStats(draw(exag, eo), unshaded);
                    row(csv, in.name, vl, "exaggerated", s.label(), r, lit, sec);
                    if (&s == &all.front())
                        std::printf("%-12s %-10s default: form %.2f, detail %.2fx lit, grain %.2f of it, spread %.2fx lit, "
                                    "black %.3f, dark %.3f, white %+.3f of lit's\n", in.name.c_str(), vl.c_str(),
                                    image::formCorrelation(r, lit), r.detail / lit.detail, r.grain / r.detail,
                                    r.spread / lit.spread, r.black, r.dark, r.white - lit.white);
                }
                std::fflush(stdout);
            }
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_look: error: %s\n", e.what());
        return 1;
    }
}
