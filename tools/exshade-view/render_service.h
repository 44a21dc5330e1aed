// exshade/tools/exshade-view/render_service.h — the viewer's renderer: the stacks it was started
// with, a Scene per stack, and one queue of requests rendered in turn.
// Contract: each stack is loaded once (constructor). A request runs on the service's one worker
// thread, in arrival order, each render using every thread the process may (TBB); the caller
// waits for its reply. A Scene is kept per stack and rebuilt only when a request's scene-level
// choices differ from its own (transfer function, step, model, level, levels; the old one is
// freed first, so a stack holds one Scene at a time); every other option is a frame of it. A
// request with a stream replaces the one of the same stream still waiting, which is answered 409;
// beyond `maxWaiting` waiting requests the answer is 503. Errors are replies, never exceptions: a
// UsageError is a 400 with its one-line message, any other error a 500.
#pragma once
#include "image/image_io.h"
#include "render/renderer.h"
#include "tools/exshade-view/request.h"
#include <condition_variable>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace exshade::tools::view {

struct StackEntry {
    std::string path; ///< as the command line gives it to exshade-render (absolute)
    std::string name; ///< the file's name
    std::shared_ptr<stack::Stack> stack;
};

struct Reply {
    int status = 200;
    std::string type = "text/plain", body;
    double renderSeconds = 0.0, sceneSeconds = 0.0;
};

class RenderService {
public:
    /// What a request asks for: the image (PNG or EXR), the point a pixel shows (JSON), the camera
    /// its options make (JSON), or the exshade-render command line of its image (text; checked
    /// against the stack as the image is).
    enum class Kind { Image, Pick, Camera, Command };

    /// Loads every stack (the errors of stack::loadForRendering) and starts the worker, which
    /// builds each stack's default Scene first.
    RenderService(const std::vector<std::string>& paths, size_t maxWaiting = 32);
    ~RenderService();
    RenderService(const RenderService&) = delete;
    RenderService& operator=(const RenderService&) = delete;

    const std::vector<StackEntry>& stacks() const { return mStacks; }
    std::vector<std::string> paths() const;
    /// Queues `request` and waits for its reply.
    Reply submit(Kind kind, Request request);
    /// Answers every waiting request 503 and stops the worker once its render is done.
    void stop();

private:
    struct Job {
        Kind kind;
        Request request;
        std::promise<Reply> reply;
        bool warmUp = false;
    };
    void work();
    Reply perform(const Job& job);
    const exshade::render::Scene& sceneFor(const Request& request, const exshade::render::RenderOptions& options,
                                          const exshade::render::TransferFunction& tf, double& seconds);

    std::vector<StackEntry> mStacks;
    struct Built {
        std::string tf;
        exshade::render::SceneOptions options;
        std::unique_ptr<exshade::render::Scene> scene;
    };
    std::vector<Built> mScenes;     ///< one per stack (worker thread only)
    exshade::render::Image mImage;  ///< reused frame to frame (worker thread only)
    exshade::image::ImageEncoder mEncoder; ///< its encoding memory, likewise
    size_t mMaxWaiting;
    std::mutex mMutex;
    std::condition_variable mWake;
    std::deque<std::shared_ptr<Job>> mWaiting;
    bool mStopping = false;
    std::thread mWorker;
};

} // namespace exshade::tools::view
