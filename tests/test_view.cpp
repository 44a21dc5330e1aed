// exshade tests: exshade-view's request parser (the same parse as exshade-render's command line),
// its serving checks (Host, token, cookie), its render service (the PNG is --preview's, a Scene is
// rebuilt only for scene-level choices) and the pick (the point where a ray's opacity reaches one
// half).
#include "image/image_io.h"
#include "render/pick.h"
#include "support/render_helpers.h"
#include "support/testing.h"
#include "grids/scenes.h"
#include "stack/stack_file.h"
#include "tools/exshade-view/http_server.h"
#include "tools/exshade-view/render_service.h"
#include "tools/exshade-view/request.h"
#include <gtest/gtest.h>
#include <cstdio>
#include <set>

using namespace exshade;
using tools::view::Params;
using tools::view::parseRequest;

namespace {

const std::vector<std::string> kPaths = {"/data/a.vdb", "/data/b c.vdb"};
constexpr int64_t kMax = 1 << 22;

/// The UsageError message of exshade-render's own parser for `extra` appended to a valid command line.
std::string commandLineError(std::vector<std::string> extra)
{
    std::vector<std::string> args = {"exshade-render", "in.vdb", "-o", "out.exr"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    try {
        tools::render::parse(int(argv.size()), argv.data());
    } catch (const UsageError& e) {
        return e.what();
    }
    return "";
}

std::string requestError(const Params& p)
{
    try {
        parseRequest(p, kPaths, kMax);
    } catch (const UsageError& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(ViewRequest, ParsesAsTheCommandLine)
{
    const auto r = parseRequest({{"token", "t"}, {"exaggeration", "2.5"}, {"view", "superior"}, {"res", "256,128"},
                                 {"no-skip", "1"}, {"ortho", "0"}, {"azimuth", "-30"}, {"stack", "1"}, {"format", "exr"},
                                 {"stream", "s1"}},
                                kPaths, kMax);
    EXPECT_EQ(r.stack, 1u);
    EXPECT_TRUE(r.exr);
    EXPECT_EQ(r.stream, "s1");
    EXPECT_EQ(r.cli.input, kPaths[1]);
    EXPECT_DOUBLE_EQ(r.cli.render.shade.exaggeration, 2.5);
    EXPECT_EQ(r.cli.camera.view, render::View::Superior);
    EXPECT_EQ(r.cli.camera.width, 256);
    EXPECT_EQ(r.cli.camera.height, 128);
    EXPECT_FALSE(r.cli.render.skip);
    EXPECT_FALSE(r.cli.camera.orthographic);
    EXPECT_DOUBLE_EQ(r.cli.camera.azimuth, -30.0);
    EXPECT_DOUBLE_EQ(r.cli.camera.elevation, 0.0); // a named view is canonical, as on the command line
    const std::vector<std::string> want = {"exshade-render", kPaths[1], "-o", "view.exr", "--preview", "view.png",
                                           "--exaggeration", "2.5", "--view", "superior", "--res", "256,128",
                                           "--no-skip", "--azimuth", "-30"};
    EXPECT_EQ(r.args, want);
}

TEST(ViewRequest, BadValuesGetTheCommandLinesMessage)
{
    const std::vector<std::pair<std::string, std::string>> bad = {
        {"exaggeration", "abc"}, {"exaggeration", "-1"}, {"res", "0,0"}, {"shading", "phong"}, {"light", "1,2"},
        {"termination", "0.2"}, {"view", "north"}, {"levels", "99"}, {"focus-radius", "3"}};
    for (const auto& [k, v] : bad) {
        const std::string want = commandLineError({"--" + k, v});
        ASSERT_FALSE(want.empty()) << k << "=" << v;
        EXPECT_EQ(requestError({{k, v}}), want) << k << "=" << v;
        EXPECT_NE(want.find("--" + k), std::string::npos) << want;
    }
}

TEST(ViewRequest, RefusesWhatNamesFilesOrProcesses)
{
    for (const auto& name : tools::view::forbiddenOptions()) {
        const std::string e = requestError({{name, "x"}});
        EXPECT_NE(e.find("--" + name), std::string::npos) << name << ": " << e;
    }
    EXPECT_NE(requestError({{"tf", "/etc/passwd"}}).find("preset"), std::string::npos);
    EXPECT_EQ(requestError({{"tf", "ct-bone"}}), "");
    EXPECT_EQ(requestError({{"bogus", "1"}}), "unknown option '--bogus' (see exshade-render --help)");
    EXPECT_NE(requestError({{"ortho", "yes"}}).find("1 or 0"), std::string::npos);
    EXPECT_NE(requestError({{"stack", "2"}}).find("stack"), std::string::npos);
    EXPECT_NE(requestError({{"format", "tiff"}}).find("format"), std::string::npos);
    EXPECT_NE(requestError({{"x", "3"}}).find("both"), std::string::npos);
    EXPECT_NE(requestError({{"res", "2049,2048"}}).find("--max-pixels"), std::string::npos);
    EXPECT_EQ(requestError({{"res", "2048,2048"}}), "");
}

TEST(ViewRequest, TheShellCommandReadsBackAsItsArguments)
{
    const std::vector<std::string> args = {"exshade-render", "/d/it's a file.vdb", "--light", "-1,1,1", "--tf", "a b", "$HOME", "x;y"};
    const std::string dir = tst::tempDir("view_shell");
    const std::string out = dir + "/args.txt";
    ASSERT_EQ(tst::run("printf '%s\\n' " + tools::view::shellCommand(args).substr(std::string("exshade-render ").size()) +
                       " > " + out), 0);
    std::FILE* f = std::fopen(out.c_str(), "r");
    ASSERT_TRUE(f);
    std::vector<std::string> back;
    char line[256];
    while (std::fgets(line, sizeof line, f)) back.emplace_back(std::string(line, std::strlen(line) - 1));
    std::fclose(f);
    EXPECT_EQ(back, std::vector<std::string>(args.begin() + 1, args.end()));
}

TEST(ViewServing, HostNamesTheServer)
{
    using tools::view::hostAllowed;
    EXPECT_TRUE(hostAllowed("127.0.0.1:8470", 8470, {}));
    EXPECT_TRUE(hostAllowed("LOCALHOST:8470", 8470, {}));
    EXPECT_TRUE(hostAllowed("[::1]:8470", 8470, {}));
    EXPECT_FALSE(hostAllowed("127.0.0.1:8471", 8470, {}));
    EXPECT_FALSE(hostAllowed("127.0.0.1", 8470, {}));
    EXPECT_FALSE(hostAllowed("evil.example:8470", 8470, {}));       // DNS rebinding
    EXPECT_FALSE(hostAllowed("127.0.0.1.evil.example:8470", 8470, {}));
    EXPECT_TRUE(hostAllowed("viz.lab:8470", 8470, {"viz.lab"}));
    EXPECT_FALSE(hostAllowed("", 8470, {}));
    EXPECT_TRUE(hostAllowed("localhost", 80, {}));
}

TEST(ViewServing, TokensAndCookies)
{
    using namespace tools::view;
    std::set<std::string> seen;
    for (int i = 0; i < 20; ++i) {
        const std::string t = randomToken();
        ASSERT_EQ(t.size(), 32u);
        for (char c : t) EXPECT_TRUE(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') << t;
        seen.insert(t);
    }
    EXPECT_EQ(seen.size(), 20u);
    EXPECT_TRUE(tokenMatches("abc", "abc"));
    EXPECT_FALSE(tokenMatches("abd", "abc"));
    EXPECT_FALSE(tokenMatches("ab", "abc"));
    EXPECT_FALSE(tokenMatches("", ""));
    EXPECT_EQ(cookieValue("a=1; exshade-view-8470=T0K; b=2", "exshade-view-8470"), "T0K");
    EXPECT_EQ(cookieValue("exshade-view-8471=X", "exshade-view-8470"), "");
    EXPECT_EQ(cookieValue("xexshade-view-8470=X", "exshade-view-8470"), "");
}

namespace {

/// A sphere stack written to a file, and the request that frames it at n x n.
struct SphereFile {
    std::string path;
    SphereFile()
    {
        path = tst::tempDir("view_service") + "/sphere.vdb";
        stack::writeStack(path, tst::prepStack(grids::sample(grids::sphere(0.6, 0.3), {48, 48, 48}), 3));
    }
};

tools::view::Request sphereRequest(const std::string& path, Params p)
{
    p.emplace_back("res", "64,64");
    return parseRequest(p, {path}, kMax);
}

} // namespace

TEST(ViewService, ThePngIsThePreviewsAndScenesFollowSceneChoices)
{
    openvdb::initialize();
    const SphereFile f;
    tools::view::RenderService service({f.path});
    using Kind = tools::view::RenderService::Kind;
    const Params look = {{"exaggeration", "3"}, {"azimuth", "40"}, {"background", "0.2,0.4,0.6"}};
    const auto a = service.submit(Kind::Image, sphereRequest(f.path, look));
    ASSERT_EQ(a.status, 200) << a.body;
    EXPECT_EQ(a.type, "image/png");
    EXPECT_EQ(a.sceneSeconds, 0.0); // the default Scene, built at start

    // exshade-render's own path: the same options, its run's render options and preview
    const auto q = sphereRequest(f.path, look);
    const auto st = service.stacks()[0].stack;
    const auto ro = tools::render::renderOptionsFor(q.cli, *st);
    const render::Scene scene(st, tools::render::transferFunctionFor(q.cli, *st), ro);
    const auto img = render::render(scene, render::cameraFor(scene, q.cli.camera), ro);
    EXPECT_EQ(a.body, image::encodePng(img, q.cli.background, "x.png"));

    // a frame choice reuses the Scene, a scene choice builds one
    EXPECT_EQ(service.submit(Kind::Image, sphereRequest(f.path, {{"light", "1,0,1"}})).sceneSeconds, 0.0);
    const auto lit = service.submit(Kind::Image, sphereRequest(f.path, {{"shading", "lit"}}));
    EXPECT_EQ(lit.status, 200);
    EXPECT_GT(lit.sceneSeconds, 0.0);
    EXPECT_GT(service.submit(Kind::Image, sphereRequest(f.path, {{"step", "0.7"}})).sceneSeconds, 0.0);

    const auto exr = service.submit(Kind::Image, sphereRequest(f.path, {{"format", "exr"}, {"depth", "1"}}));
    ASSERT_EQ(exr.status, 200) << exr.body;
    ASSERT_GE(exr.body.size(), 4u);
    EXPECT_EQ(std::string(exr.body, 0, 4), std::string("\x76\x2f\x31\x01", 4)); // OpenEXR's magic number

    // errors found only against the stack are 400s with their message
    const auto bad = service.submit(Kind::Image, sphereRequest(f.path, {{"levels", "8"}}));
    EXPECT_EQ(bad.status, 400);
    EXPECT_NE(bad.body.find("--levels"), std::string::npos) << bad.body;

    const auto cam = service.submit(Kind::Camera, sphereRequest(f.path, {}));
    EXPECT_EQ(cam.status, 200);
    EXPECT_NE(cam.body.find("\"eye\""), std::string::npos);
    const auto pick = service.submit(Kind::Pick, sphereRequest(f.path, {{"x", "32"}, {"y", "32"}}));
    EXPECT_NE(pick.body.find("\"hit\":true"), std::string::npos) << pick.body;
    EXPECT_EQ(service.submit(Kind::Pick, sphereRequest(f.path, {})).status, 400); // no position
    service.stop();
    EXPECT_EQ(service.submit(Kind::Image, sphereRequest(f.path, {})).status, 503);
}

TEST(Pick, FindsWhereTheRaysOpacityReachesOneHalf)
{
    const auto s = tst::prepStack(grids::sample(grids::sphere(0.6, 0.3), {48, 48, 48}), 2);
    render::RenderOptions ro;
    ro.model = shading::Model::None;
    ro.termination = 1.0; // every sample composited: the pixel's alpha is the ray's whole opacity
    const auto tf = render::TransferFunction::preset("auto", tst::frameOf(s));
    const render::Scene scene(std::make_shared<const stack::Stack>(s), tf, ro);
    const render::Camera cam = render::cameraFor(scene, tst::smallCamera(48));
    const render::Image img = render::render(scene, cam, ro);
    int hits = 0, compared = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x) {
            const float alpha = img.rgba[size_t(y * 48 + x) * 4 + 3];
            if (std::fabs(alpha - 0.5f) < 0.02f) continue; // at the threshold the two may round apart
            const auto p = render::pick(scene, cam, x + 0.5, y + 0.5);
            ++compared;
            EXPECT_EQ(p.has_value(), alpha > 0.5f) << x << "," << y << " alpha " << alpha;
            if (!p) continue;
            ++hits;
            // on the pixel's ray, in front of the sphere's centre, and nearer the eye at 0.9 than at 0.1
            const render::Ray r = cam.ray(x + 0.5, y + 0.5);
            const glm::dvec3 d = *p - r.origin;
            EXPECT_LT(glm::length(d - glm::dot(d, r.dir) * r.dir), 1e-9);
            const auto p9 = render::pick(scene, cam, x + 0.5, y + 0.5, 0.9);
            const auto p1 = render::pick(scene, cam, x + 0.5, y + 0.5, 0.1);
            ASSERT_TRUE(p1);
            EXPECT_LE(glm::dot(*p1 - r.origin, r.dir), glm::dot(d, r.dir));
            if (p9) { EXPECT_GE(glm::dot(*p9 - r.origin, r.dir), glm::dot(d, r.dir)); }
        }
    EXPECT_GT(hits, 200);
    EXPECT_GT(compared, 2000);
    EXPECT_FALSE(render::pick(scene, cam, -100.0, -100.0)); // a ray that misses the volume
}
