#include "tools/exshade-view/render_service.h"
#include "common/error.h"
#include "common/progress.h"
#include "image/image_io.h"
#include "render/pick.h"
#include "stack/load.h"
#include <nlohmann/json.hpp>
#include <cstdint>
#include <filesystem>
#include <limits>

namespace exshade::tools::view {

namespace renderer = exshade::render;

namespace {

nlohmann::json triple(const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

/// Whether a scene built for `built` serves a frame of `want` (the choices its model reads).
bool sameScene(const renderer::SceneOptions& built, const renderer::SceneOptions& want)
{
    using shading::Model;
    if (built.model != want.model || built.step != want.step || built.brickBytes != want.brickBytes) return false;
    if ((want.model == Model::Lit || want.model == Model::Toon) && built.level != want.level) return false;
    if (want.model == Model::Exaggerated && built.levels != want.levels) return false;
    return true;
}

} // namespace

RenderService::RenderService(const std::vector<std::string>& paths, size_t maxWaiting) : mMaxWaiting(maxWaiting)
{
    for (const auto& p : paths) {
        StackEntry e;
        e.path = std::filesystem::absolute(p).lexically_normal().string();
        e.name = std::filesystem::path(p).filename().string();
        e.stack = stack::loadForRendering(p, "", false);
        mStacks.push_back(std::move(e));
    }
    mScenes.resize(mStacks.size());
    for (size_t i = 0; i < mStacks.size(); ++i) { // each stack's default Scene, before the first request
        auto job = std::make_shared<Job>();
        job->kind = Kind::Camera;
        job->request = parseRequest({{"stack", std::to_string(i)}}, this->paths(), std::numeric_limits<int64_t>::max());
        job->warmUp = true;
        mWaiting.push_back(std::move(job));
    }
    mWorker = std::thread([this] { work(); });
}

RenderService::~RenderService()
{
    stop();
    if (mWorker.joinable()) mWorker.join();
}

std::vector<std::string> RenderService::paths() const
{
    std::vector<std::string> out;
    for (const auto& s : mStacks) out.push_back(s.path);
    return out;
}

Reply RenderService::submit(Kind kind, Request request)
{
    auto job = std::make_shared<Job>();
    job->kind = kind;
    job->request = std::move(request);
    std::future<Reply> reply = job->reply.get_future();
    {
        const std::lock_guard<std::mutex> lock(mMutex);
        if (mStopping) return {503, "text/plain", "the viewer is stopping"};
        const std::string& stream = job->request.stream;
        if (!stream.empty()) {
            for (auto it = mWaiting.begin(); it != mWaiting.end();) {
                if (!(*it)->warmUp && (*it)->request.stream == stream) {
                    (*it)->reply.set_value({409, "text/plain", "superseded by a newer request of stream " + stream});
                    it = mWaiting.erase(it);
                } else {
                    ++it;
                }
            }
        }
        if (mWaiting.size() >= mMaxWaiting)
            return {503, "text/plain", "busy: " + std::to_string(mWaiting.size()) + " requests wait; try again"};
        mWaiting.push_back(job);
    }
    mWake.notify_one();
    return reply.get();
}

void RenderService::stop()
{
    {
        const std::lock_guard<std::mutex> lock(mMutex);
        mStopping = true;
        for (auto& j : mWaiting)
            if (!j->warmUp) j->reply.set_value({503, "text/plain", "the viewer is stopping"});
        mWaiting.clear();
    }
    mWake.notify_all();
}

void RenderService::work()
{
    for (;;) {
        std::shared_ptr<Job> job;
        {
            std::unique_lock<std::mutex> lock(mMutex);
            mWake.wait(lock, [this] { return mStopping || !mWaiting.empty(); });
            if (mStopping) return;
            job = mWaiting.front();
            mWaiting.pop_front();
        }
        Reply r = perform(*job);
        if (!job->warmUp) job->reply.set_value(std::move(r));
    }
}

const renderer::Scene& RenderService::sceneFor(const Request& request, const renderer::RenderOptions& options,
                                               const renderer::TransferFunction& tf, double& seconds)
{
    Built& b = mScenes[request.stack];
    if (b.scene && b.tf == request.cli.tf && sameScene(b.options, options)) return *b.scene;
    b.scene.reset(); // the old one first: one Scene a stack at a time
    Timer t;
    b.scene = std::make_unique<renderer::Scene>(mStacks[request.stack].stack, tf, options);
    seconds = t.seconds();
    b.tf = request.cli.tf;
    b.options = options;
    return *b.scene;
}

Reply RenderService::perform(const Job& job)
{
    Reply reply;
    try {
        const Request& q = job.request;
        const stack::Stack& st = *mStacks[q.stack].stack;
        renderer::RenderOptions options = tools::render::renderOptionsFor(q.cli, st);
        options.progress = false;
        const auto tf = tools::render::transferFunctionFor(q.cli, st);
        const renderer::Scene& scene = sceneFor(q, options, tf, reply.sceneSeconds);
        const renderer::Camera camera = renderer::cameraFor(scene, q.cli.camera);
        switch (job.kind) {
        case Kind::Camera:
            reply.type = "application/json";
            reply.body = nlohmann::json{{"eye", triple(camera.eye())}, {"lookat", triple(camera.lookat())},
                                        {"up", triple(camera.up())}, {"label", camera.viewLabel()}}.dump();
            break;
        case Kind::Command:
            reply.type = "text/plain; charset=utf-8";
            reply.body = shellCommand(q.args) + "\n";
            break;
        case Kind::Pick: {
            if (!q.at) throw UsageError("x and y: a pick needs the image position");
            const auto p = renderer::pick(scene, camera, (*q.at)[0], (*q.at)[1]);
            reply.type = "application/json";
            reply.body = (p ? nlohmann::json{{"hit", true}, {"point", triple(*p)}} : nlohmann::json{{"hit", false}}).dump();
            break;
        }
        case Kind::Image: {
            renderer::RenderStats stats;
            renderer::render(scene, camera, options, mImage, &stats);
            reply.renderSeconds = stats.seconds;
            if (q.exr) {
                reply.type = "image/x-exr";
                reply.body = mEncoder.exr(mImage, tools::render::exrOptionsFor(q.cli, options, tf, st, q.cli.camera, camera),
                                       "view.exr");
            } else {
                reply.type = "image/png";
                reply.body = mEncoder.png(mImage, q.cli.background, "view.png");
            }
            break;
        }
        }
    } catch (const UsageError& e) {
        reply = {400, "text/plain", e.what()};
    } catch (const std::exception& e) {
        reply = {500, "text/plain", e.what()};
    }
    return reply;
}

} // namespace exshade::tools::view
