// exshade/tools/exshade-view/view_tool.cpp — exshade-view: serve a page that renders stacks with
// exshade-render's options, and the HTTP API it uses (docs/VIEWER.md). Thin shell over
// RenderService (the stacks, Scenes and render queue) and HttpServer.
#include "tools/exshade-view/view_tool.h"
#include "common/error.h"
#include "common/parse.h"
#include "common/tool.h"
#include "tools/exshade-view/http_server.h"
#include "tools/exshade-view/render_service.h"
#include <openvdb/openvdb.h>
#include <csignal>
#include <cstdio>
#include <pthread.h>
#include <chrono>
#include <thread>

namespace exshade::tools::view {

cli::CommandLine commandLine(Cli& c)
{
    cli::CommandLine cl("exshade-view", "exshade-view STACK [STACK...] [options]",
        "Serves a page that renders the stacks (or any volume exshade-render reads) with exshade-render's\n"
        "options, interactively, and the HTTP API it uses (docs/VIEWER.md). Prints the URL to open; Ctrl-C stops it.");
    cl.section("serving");
    cl.number("--port", "N", "the port; 0: any free one", c.port, 0, 65535);
    cl.text("--host", "ADDR", "the address to listen on (not this machine's loopback: needs --allow-host)", c.host);
    cl.option("--allow-host", "NAME", "a Host name to answer besides 127.0.0.1, localhost and [::1] (repeatable)",
              [&c](const std::string& v) { c.allowHosts.push_back(v); });
    cl.text("--token", "T", "the token every request needs (at least 16 of [A-Za-z0-9_-])", c.token, "32 random characters");
    cl.section("rendering");
    cl.number("--threads", "N", "render threads, 0 = all cores", c.threads, 0, 1024);
    cl.number("--max-pixels", "N", "the largest image a request may ask for, in pixels", c.maxPixels, 1, 1LL << 28);
    cl.helpFlag("-h,--help", "this text");
    return cl;
}

Cli parse(int argc, char** argv)
{
    Cli c;
    auto cl = commandLine(c);
    if (!cl.parse(argc, argv, c.stacks)) {
        c.help = cl.help();
        return c;
    }
    if (c.stacks.empty()) throw UsageError("no stack given (see --help)");
    const bool loopback = c.host == "127.0.0.1" || c.host == "::1" || c.host == "localhost";
    if (!loopback && c.allowHosts.empty())
        throw UsageError("--host " + c.host + ": a server beyond this machine needs the Host names it answers to "
                                              "(--allow-host NAME), against DNS rebinding");
    if (!c.token.empty()) {
        bool ok = c.token.size() >= 16;
        for (char ch : c.token) ok = ok && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_');
        if (!ok) throw UsageError("--token: at least 16 characters, each of A-Z a-z 0-9 - _");
    }
    return c;
}

int run(const Cli& cli)
{
    if (!cli.help.empty()) { std::fputs(cli.help.c_str(), stdout); return 0; }
    // SIGINT and SIGTERM are taken by one thread (sigwait), which stops the server; every thread
    // started from here on inherits the mask
    // (their default action first: a shell starts a background job with SIGINT ignored, and an
    // ignored signal never reaches sigwait)
    sigset_t stopSignals;
    sigemptyset(&stopSignals);
    sigaddset(&stopSignals, SIGINT);
    sigaddset(&stopSignals, SIGTERM);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    pthread_sigmask(SIG_BLOCK, &stopSignals, nullptr);

    openvdb::initialize();
    const ThreadLimit threads(cli.threads);
    RenderService service(cli.stacks);
    ServerOptions so;
    so.host = cli.host;
    so.port = cli.port;
    so.allowHosts = cli.allowHosts;
    so.token = cli.token;
    so.maxPixels = cli.maxPixels;
    HttpServer server(service, so);
    server.bind();
    std::thread signals([&] {
        int sig = 0;
        sigwait(&stopSignals, &sig);
        // no new connection, no new render; the connections open (a browser keeps one alive) end
        // at their read timeout, which a Ctrl-C does not wait for beyond a moment
        server.stop();
        service.stop();
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        std::fprintf(stderr, "exshade-view: stopped\n");
        exitDone();
    });
    signals.detach(); // when the server stops otherwise, it waits on in sigwait until the process ends
    const size_t n = service.stacks().size();
    std::printf("exshade-view: serving %zu stack%s at %s\n", n, n == 1 ? "" : "s", server.url().c_str());
    std::fflush(stdout);
    const bool ok = server.listen(); // returns once the signal thread stopped it, which then ends the process
    service.stop();
    if (!ok) { // not thrown: the signal thread still refers to what run() holds
        std::fprintf(stderr, "exshade-view: error: the server stopped on an error\n");
        std::fflush(stderr);
        std::_Exit(1);
    }
    std::this_thread::sleep_for(std::chrono::seconds(5)); // the signal thread ends the process
    exitDone();
}

int run(int argc, char** argv) { return run(parse(argc, argv)); }

} // namespace exshade::tools::view
