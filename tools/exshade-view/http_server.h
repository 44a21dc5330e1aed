// exshade/tools/exshade-view/http_server.h — the viewer's HTTP side (cpp-httplib): the page, the
// API of docs/VIEWER.md, and the checks every request passes first.
// Contract: every request needs the token (query token=, or the cookie exshade-view-PORT that
// GET / with the token sets), a Host header naming the server (127.0.0.1, localhost, [::1] or an
// allowed name, with its port) and, when it sends an Origin, the server's own origin; anything
// else is 403. Only GET (and HEAD) of the page's files and the API's paths are served (else 404);
// errors are one line of text/plain. Slow or cut connections are bounded by read and write
// timeouts and never hold the renderer (which renders one request at a time, RenderService).
#pragma once
#include "tools/exshade-view/render_service.h"
#include <memory>
#include <string>
#include <vector>

namespace httplib { class Server; }

namespace exshade::tools::view {

struct ServerOptions {
    std::string host = "127.0.0.1"; ///< the address bound
    int port = 8470;                ///< 0: any free port
    std::vector<std::string> allowHosts; ///< Host names answered besides the loopback ones
    std::string token;              ///< required of every request
    int64_t maxPixels = int64_t(2048) * 2048;
};

/// Whether `host` (a Host header) names a server at `port` by a loopback name or one of `allowed`.
bool hostAllowed(const std::string& host, int port, const std::vector<std::string>& allowed);
/// 32 random characters of [A-Za-z0-9_-] (from the system's random source).
std::string randomToken();
/// Whether the token `given` (from a query or a cookie header) is `token` (compared in constant time).
bool tokenMatches(const std::string& given, const std::string& token);
/// The value of cookie `name` in a Cookie header, or empty.
std::string cookieValue(const std::string& header, const std::string& name);

class HttpServer {
public:
    HttpServer(RenderService& service, ServerOptions options);
    ~HttpServer();
    /// Binds (FileError-like UsageError naming --port or --host when it cannot); returns the port.
    int bind();
    /// Serves until stop(); returns false when the server failed.
    bool listen();
    void stop();
    /// http://HOST:PORT/?token=TOKEN, the address to open.
    std::string url() const;

private:
    void routes();
    RenderService& mService;
    ServerOptions mOptions;
    std::unique_ptr<httplib::Server> mServer;
};

} // namespace exshade::tools::view
