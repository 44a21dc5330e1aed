#include "tools/exshade-view/http_server.h"
#include "common/error.h"
#include "tools/exshade-view/page_files.h"
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace exshade::tools::view {

namespace {

std::string lower(std::string s)
{
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

/// `text` on one line: a control character (a value echoed in a message may hold any) as \xNN.
std::string oneLine(const std::string& text)
{
    std::string out;
    for (const char c : text) {
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned char>(c));
            out += buf;
        } else {
            out += c;
        }
    }
    return out;
}

void sendText(httplib::Response& res, int status, const std::string& text)
{
    res.status = status;
    res.set_content(oneLine(text) + "\n", "text/plain; charset=utf-8");
}

Params paramsOf(const httplib::Request& req)
{
    Params p;
    for (const auto& [k, v] : req.params) p.emplace_back(k, v);
    return p;
}

/// The options /render takes, by section, as the page builds its controls from them.
std::string optionsJson()
{
    tools::render::Cli c;
    const auto cl = tools::render::commandLine(c);
    nlohmann::json sections = nlohmann::json::array();
    for (const auto& o : cl.options()) {
        if (o.name.compare(0, 2, "--") != 0) continue;
        const std::string name = o.name.substr(2);
        const auto& no = forbiddenOptions();
        if (name == "help" || std::find(no.begin(), no.end(), name) != no.end()) continue;
        if (sections.empty() || sections.back()["name"] != o.section)
            sections.push_back({{"name", o.section}, {"options", nlohmann::json::array()}});
        nlohmann::json j{{"name", name}, {"value", o.valueName}, {"help", o.help}, {"default", o.shownDefault},
                         {"choices", o.choices}, {"integer", o.integer}};
        if (o.lo) j["min"] = *o.lo;
        if (o.hi) j["max"] = *o.hi;
        sections.back()["options"].push_back(std::move(j));
    }
    return nlohmann::json{{"sections", sections}}.dump();
}

std::string stacksJson(const RenderService& service)
{
    nlohmann::json out = nlohmann::json::array();
    size_t i = 0;
    for (const auto& s : service.stacks()) {
        const auto& info = s.stack->info;
        const bool anatomical = info.frame == "RAS";
        nlohmann::json views = nlohmann::json::array();
        if (anatomical)
            for (const auto v : exshade::render::allViews()) views.push_back(exshade::render::viewName(v));
        const auto box = s.stack->density->evalActiveVoxelBoundingBox();
        const auto& xf = s.stack->density->transform();
        openvdb::Vec3d lo(1e300), hi(-1e300);
        for (int c = 0; c < 8; ++c) { // the active box's corners, in world space
            const openvdb::Vec3d p((c & 1) ? box.max().x() : box.min().x(), (c & 2) ? box.max().y() : box.min().y(),
                                   (c & 4) ? box.max().z() : box.min().z());
            const openvdb::Vec3d w = xf.indexToWorld(p);
            lo = openvdb::math::minComponent(lo, w);
            hi = openvdb::math::maxComponent(hi, w);
        }
        out.push_back({{"index", i++}, {"name", s.name}, {"levels", s.stack->levels.size()},
                       {"sigmas", info.levelSigmas}, {"anatomical", anatomical}, {"views", views},
                       {"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}});
    }
    return out.dump();
}

} // namespace

bool hostAllowed(const std::string& hostHeader, int port, const std::vector<std::string>& allowed)
{
    const std::string host = lower(hostHeader);
    std::string name = host, portText;
    const auto colon = host.rfind(':');
    if (colon != std::string::npos && host.find(']', colon) == std::string::npos) {
        name = host.substr(0, colon);
        portText = host.substr(colon + 1);
    }
    if (portText.empty() ? port != 80 : portText != std::to_string(port)) return false;
    if (name == "127.0.0.1" || name == "localhost" || name == "[::1]") return true;
    for (const auto& a : allowed)
        if (lower(a) == name) return true;
    return false;
}

std::string randomToken()
{
    static const char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
    unsigned char bytes[32];
    std::ifstream in("/dev/urandom", std::ios::binary);
    if (!in.read(reinterpret_cast<char*>(bytes), sizeof bytes))
        throw Error("exshade-view: cannot read /dev/urandom for the token: " + std::string(std::strerror(errno)));
    std::string t;
    for (unsigned char b : bytes) t += kAlphabet[b & 63]; // 64 symbols: each byte's low 6 bits, uniform
    return t;
}

bool tokenMatches(const std::string& given, const std::string& token)
{
    if (given.size() != token.size() || token.empty()) return false;
    unsigned char diff = 0;
    for (size_t i = 0; i < token.size(); ++i) diff |= static_cast<unsigned char>(given[i] ^ token[i]);
    return diff == 0;
}

std::string cookieValue(const std::string& header, const std::string& name)
{
    size_t pos = 0;
    while (pos < header.size()) {
        size_t end = header.find(';', pos);
        if (end == std::string::npos) end = header.size();
        std::string item = header.substr(pos, end - pos);
        const size_t a = item.find_first_not_of(' ');
        item = a == std::string::npos ? "" : item.substr(a);
        const size_t eq = item.find('=');
        if (eq != std::string::npos && item.substr(0, eq) == name) return item.substr(eq + 1);
        pos = end + 1;
    }
    return "";
}

HttpServer::HttpServer(RenderService& service, ServerOptions options)
    : mService(service), mOptions(std::move(options)), mServer(std::make_unique<httplib::Server>())
{
    if (mOptions.token.empty()) mOptions.token = randomToken();
    routes();
}

HttpServer::~HttpServer() = default;

int HttpServer::bind()
{
    const int asked = mOptions.port;
    const bool ok = mOptions.port == 0 ? (mOptions.port = mServer->bind_to_any_port(mOptions.host)) > 0
                                       : mServer->bind_to_port(mOptions.host, mOptions.port);
    if (!ok)
        throw UsageError("--port " + std::to_string(asked) + " --host " + mOptions.host +
                         ": cannot listen there (in use, or not an address of this machine); --port 0 takes any free port");
    return mOptions.port;
}

bool HttpServer::listen() { return mServer->listen_after_bind(); }

void HttpServer::stop() { mServer->stop(); }

std::string HttpServer::url() const
{
    const std::string& h = mOptions.host;
    // the name bound when it is a loopback one (localhost may resolve to ::1 first)
    const std::string name = h == "localhost" ? "localhost"
                             : h == "::1"     ? "[::1]"
                             : h == "127.0.0.1" || mOptions.allowHosts.empty() ? "127.0.0.1"
                                                                                 : mOptions.allowHosts.front();
    return "http://" + name + ":" + std::to_string(mOptions.port) + "/?token=" + mOptions.token;
}

void HttpServer::routes()
{
    httplib::Server& s = *mServer;
    // a thread a connection (cpp-httplib): enough for many idle browser connections, each closed
    // after 2 s without a request, and a slow sender after 2 s without a byte
    s.new_task_queue = [] { return new httplib::ThreadPool(64); };
    s.set_read_timeout(2, 0);
    s.set_write_timeout(5, 0);
    s.set_keep_alive_timeout(2);
    s.set_keep_alive_max_count(1000);
    s.set_payload_max_length(1 << 16);
    s.set_default_headers({{"Cache-Control", "no-store"}, {"X-Content-Type-Options", "nosniff"},
                           {"Referrer-Policy", "no-referrer"}, {"X-Frame-Options", "DENY"},
                           {"Content-Security-Policy", "default-src 'self'; img-src 'self' blob: data:; frame-ancestors 'none'"}});

    s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
        const std::string host = req.get_header_value("Host");
        if (!hostAllowed(host, mOptions.port, mOptions.allowHosts)) {
            sendText(res, 403, "forbidden: Host '" + host + "' does not name this server");
            return httplib::Server::HandlerResponse::Handled;
        }
        if (req.has_header("Origin") && lower(req.get_header_value("Origin")) != "http://" + lower(host)) {
            sendText(res, 403, "forbidden: Origin '" + req.get_header_value("Origin") + "' is not this server");
            return httplib::Server::HandlerResponse::Handled;
        }
        // a browser says where a request comes from: a page of another local port is "same-site"
        // (SameSite ignores ports) and would carry the cookie; only this page's requests and ones
        // the user typed ("none") are served
        if (req.has_header("Sec-Fetch-Site")) {
            const std::string site = lower(req.get_header_value("Sec-Fetch-Site"));
            if (site != "same-origin" && site != "none") {
                sendText(res, 403, "forbidden: a request from another site (Sec-Fetch-Site: " + site + ")");
                return httplib::Server::HandlerResponse::Handled;
            }
        }
        const std::string given = req.has_param("token")
                                      ? req.get_param_value("token")
                                      : cookieValue(req.get_header_value("Cookie"), "exshade-view-" + std::to_string(mOptions.port));
        if (!tokenMatches(given, mOptions.token)) {
            sendText(res, 403, "forbidden: the token is missing or wrong (open the URL exshade-view printed)");
            return httplib::Server::HandlerResponse::Handled;
        }
        return httplib::Server::HandlerResponse::Unhandled;
    });
    s.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        sendText(res, res.status, res.status == 404 ? "not found: " + req.path : "error " + std::to_string(res.status));
        return httplib::Server::HandlerResponse::Handled;
    }));
    s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "internal error";
        try {
            if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
            what = e.what();
        } catch (...) {
        }
        sendText(res, 500, what);
    });

    for (size_t i = 0; i < kPageFileCount; ++i) {
        const PageFile& f = kPageFiles[i];
        const std::string path = std::string(f.path) == "/index.html" ? "/" : f.path;
        s.Get(path, [this, &f](const httplib::Request& req, httplib::Response& res) {
            res.set_content(reinterpret_cast<const char*>(f.data), f.size, f.type);
            if (req.has_param("token")) // the page's own requests then carry the cookie
                res.set_header("Set-Cookie", "exshade-view-" + std::to_string(mOptions.port) + "=" + mOptions.token +
                                                 "; Path=/; HttpOnly; SameSite=Strict");
        });
    }
    s.Get("/api/options", [](const httplib::Request&, httplib::Response& res) {
        static const std::string json = optionsJson();
        res.set_content(json, "application/json");
    });
    s.Get("/api/stacks", [this](const httplib::Request&, httplib::Response& res) {
        res.set_content(stacksJson(mService), "application/json");
    });
    const auto serve = [this](RenderService::Kind kind) {
        return [this, kind](const httplib::Request& req, httplib::Response& res) {
            Request r;
            try {
                r = parseRequest(paramsOf(req), mService.paths(), mOptions.maxPixels);
            } catch (const std::exception& e) {
                sendText(res, 400, e.what());
                return;
            }
            const Reply reply = mService.submit(kind, std::move(r));
            res.status = reply.status;
            if (reply.status == 200) res.set_content(reply.body, reply.type);
            else sendText(res, reply.status, reply.body);
            char buf[32];
            std::snprintf(buf, sizeof buf, "%.6f", reply.renderSeconds);
            res.set_header("X-Render-Seconds", buf);
            std::snprintf(buf, sizeof buf, "%.6f", reply.sceneSeconds);
            res.set_header("X-Scene-Seconds", buf);
        };
    };
    s.Get("/render", serve(RenderService::Kind::Image));
    s.Get("/api/pick", serve(RenderService::Kind::Pick));
    s.Get("/api/camera", serve(RenderService::Kind::Camera));
    s.Get("/api/command", serve(RenderService::Kind::Command));
}

} // namespace exshade::tools::view
