// bench_look: how well each shading model and each exaggerated-shading setting shows form and
// detail (image/look.h), on stacks a user would bring. For every stack it renders lit, toon and
// exaggerated shading over a grid of the parameters that set the look, at 512^2 with the default
// camera and transfer function, and writes one CSV row per image: the statistics and their ratios
// to lit shading of the same stack and camera.
// Usage: bench_look OUT.csv NAME=STACK.vdb[:TF[:AZIMUTH]] [NAME=...] [--quick] [--only TEXT]
// --only TEXT keeps the default and the grid's settings whose label contains TEXT (e.g. "ab=1 ").
// TF is the transfer function for that stack (a preset name or a file, as exshade-render's --tf
// takes; default auto), AZIMUTH the default camera's orbit angle in degrees (exshade-render's
// --azimuth; default 0); with either, the stack's path must hold no ':'.
// (scripts/look.sh prepares the stacks and runs it; docs/LOOK.md reads the CSV.)
#include "common/error.h"
#include "common/parse.h"
#include "image/image_io.h"
#include "image/look.h"
#include "render/renderer.h"
#include "stack/stack_file.h"
#include <algorithm>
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
    bool normLight, normSum;
    std::string label() const
    {
        std::ostringstream s;
        s << "a=" << a << " ab=" << ab << " kb=" << kb << " g=" << gain << " amb=" << ambient << " "
          << shading::weightSchemeName(scheme) << (normLight ? " unit-light" : " raw-light")
          << (normSum ? " normalize" : " clamp");
        return s.str();
    }
};

std::vector<Setting> settings(bool quick)
{
    std::vector<Setting> out;
    const shading::Params def;
    // the defaults first
    out.push_back({def.exaggeration, def.baseExaggeration, def.baseWeight, def.detailGain, def.ambient,
                   shading::WeightScheme::Sigma, def.normalizeLight, def.normalizeSum});
    if (quick) return out;
    // the old default: a = a_b = 8, the mean of all terms, k_i = sigma_{i+1} in voxels (1, 2.24, 4.58: g = 7.8), k_b = 1
    out.push_back({8, 8, 1, 7.8f, 0.1f, shading::WeightScheme::Sigma, false, true});
    // the grid: gains, base gain, detail gain, weight scheme, eq. 3's hat, normalized or clamped sum
    for (float a : {4.0f, 8.0f})
        for (float ab : {2.0f, 4.0f})
            for (float g : {1.0f, 2.0f})
                for (auto scheme : {shading::WeightScheme::Constant, shading::WeightScheme::Sigma, shading::WeightScheme::InvSigma})
                    for (bool nl : {false, true})
                        for (bool ns : {true, false}) out.push_back({a, ab, 1.0f, g, 0.0f, scheme, nl, ns});
    // a cosine base coat (a_b = 1) and a low gain a = 2
    for (float a : {2.0f, 4.0f})
        for (bool nl : {false, true})
            for (bool ns : {true, false}) out.push_back({a, 1.0f, 1.0f, 1.0f, 0.0f, shading::WeightScheme::Sigma, nl, ns});
    // a cosine-like base coat (a_b = 1, 1.5) under a strong detail (g = 2, 3): the base coat's
    // gradation keeps lit's form where a_b = 4 turns light-facing surfaces flat white
    for (float a : {4.0f, 6.0f, 8.0f})
        for (float ab : {1.0f, 1.25f, 1.5f})
            for (float g : {2.0f, 3.0f})
                for (bool nl : {false, true}) out.push_back({a, ab, 1.0f, g, 0.0f, shading::WeightScheme::Sigma, nl, false});
    for (float ab : {1.0f, 1.25f})
        for (bool nl : {false, true}) out.push_back({6.0f, ab, 1.0f, 2.5f, 0.0f, shading::WeightScheme::Sigma, nl, false});
    // stronger scale-term gains at the default's cosine base coat: a = 8 sits on the form
    // target's edge (inia19), and form grows with a from 4 to 8
    for (float a : {10.0f, 12.0f, 16.0f})
        for (float g : {3.0f, 4.0f})
            for (bool nl : {false, true}) out.push_back({a, 1.0f, 1.0f, g, 0.0f, shading::WeightScheme::Sigma, nl, false});
    // the ambient floor, around the default
    for (float amb : {0.1f, 0.2f}) {
        Setting s = out.front();
        s.ambient = amb;
        out.push_back(s);
    }
    return out;
}

void row(std::ofstream& csv, const std::string& volume, const std::string& model, const std::string& label,
         const image::LookStats& s, const image::LookStats& lit, double seconds)
{
    csv << volume << "," << model << ",\"" << label << "\"," << s.form << "," << s.detail << "," << s.grain << ","
        << s.spread << "," << s.form / lit.form << "," << s.detail / lit.detail << "," << s.grain / std::max(s.detail, 1e-12)
        << "," << s.spread / std::max(lit.spread, 1e-12) << "," << s.washout << "," << seconds << "\n";
}

} // namespace

int main(int argc, char** argv)
{
    try {
        openvdb::initialize();
        if (argc < 3) throw UsageError("usage: bench_look OUT.csv NAME=STACK.vdb[:TF[:AZIMUTH]] ... [--quick]");
        bool quick = false;
        std::string only;
        struct Input { std::string name, path, tf; double azimuth; };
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
            if (eq == std::string::npos) throw UsageError("inputs are NAME=STACK.vdb[:TF[:AZIMUTH]], not '" + a + "'");
            std::vector<std::string> parts;
            for (size_t from = eq + 1;;) {
                const auto colon = a.find(':', from);
                parts.push_back(a.substr(from, colon == std::string::npos ? std::string::npos : colon - from));
                if (colon == std::string::npos) break;
                from = colon + 1;
            }
            if (parts.size() > 3) throw UsageError("more than NAME=STACK.vdb:TF:AZIMUTH in '" + a + "'");
            Input in{a.substr(0, eq), parts[0], parts.size() > 1 ? parts[1] : "auto",
                     parts.size() > 2 ? parseDouble("azimuth", parts[2], -3600, 3600) : 0.0};
            if (in.tf.empty()) throw UsageError("an empty transfer function after ':' in '" + a + "'");
            inputs.push_back(in);
        }
        std::ofstream csv(argv[1]);
        csv << "volume,model,setting,form,detail,grain,spread,form_vs_lit,detail_vs_lit,grain_vs_detail,spread_vs_lit,washout,seconds\n";
        auto all = settings(quick);
        if (!only.empty())
            all.erase(std::remove_if(all.begin() + 1, all.end(),
                                     [&](const Setting& s) { return s.label().find(only) == std::string::npos; }),
                      all.end());
        for (const auto& [name, path, tfName, azimuth] : inputs) {
            const auto shared = std::make_shared<const stack::Stack>(stack::readStack(path));
            const auto& st = *shared;
            const auto tf = render::TransferFunction::fromArgument(
                tfName, render::ValueFrame::of(st.info.thresholdLo, st.info.p99, st.info.valueMin, st.info.valueMax));
            render::RenderOptions ro;
            render::Scene plain(shared, tf, [] { render::RenderOptions o; o.model = shading::Model::Lit; return o; }());
            ro.model = shading::Model::Exaggerated;
            render::Scene exag(shared, tf, ro);
            render::CameraOptions co;
            co.azimuth = azimuth;
            const render::Camera cam = render::cameraFor(exag, co);
            auto run = [&](render::Scene& sc, const render::RenderOptions& o, double& sec) {
                render::RenderStats rs;
                const auto img = render::render(sc, cam, o, &rs);
                sec = rs.seconds;
                return image::lookStats(img);
            };
            double sec;
            render::RenderOptions lo;
            lo.model = shading::Model::Lit;
            const auto lit = run(plain, lo, sec);
            row(csv, name, "lit", "", lit, lit, sec);
            for (float a : {2.0f, 4.0f, 8.0f}) {
                render::RenderOptions to;
                to.model = shading::Model::Toon;
                to.shade.exaggeration = a;
                const auto s = run(plain, to, sec);
                row(csv, name, "toon", "a=" + std::to_string(int(a)), s, lit, sec);
                std::printf("%-12s toon a=%g: form %.2fx lit, detail %.2fx lit, spread %.2fx lit\n", name.c_str(), a,
                            s.form / lit.form, s.detail / lit.detail, s.spread / lit.spread);
            }
            std::printf("%-12s lit form %.3f detail %.4f grain %.4f spread %.4f (tf %s, azimuth %g)\n", name.c_str(), lit.form,
                        lit.detail, lit.grain, lit.spread, tf.name().c_str(), azimuth);
            for (const auto& s : all) {
                render::RenderOptions eo = ro;
                eo.shade.exaggeration = s.a;
                eo.shade.baseExaggeration = s.ab;
                eo.shade.baseWeight = s.kb;
                eo.shade.detailGain = s.gain;
                eo.shade.ambient = s.ambient;
                eo.shade.normalizeLight = s.normLight;
                eo.shade.normalizeSum = s.normSum;
                eo.shade.levels = int(st.levels.size());
                eo.shade.weights = shading::schemeWeights(s.scheme, st.info.levelSigmas, eo.shade.levels);
                const auto r = run(exag, eo, sec);
                row(csv, name, "exaggerated", s.label(), r, lit, sec);
                if (&s == &all.front())
                    std::printf("%-12s default exaggerated: form %.2fx lit, detail %.2fx lit, grain %.2f of its detail, "
                                "spread %.2fx lit\n", name.c_str(), r.form / lit.form, r.detail / lit.detail, r.grain / r.detail,
                                r.spread / lit.spread);
            }
            std::fflush(stdout);
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_look: error: %s\n", e.what());
        return 1;
    }
}
