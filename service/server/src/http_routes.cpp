#include "tessera/server/http_routes.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "routes_impl.hpp"
#include "tessera/core/json_limits.hpp"
#include "tessera/server/api_error.hpp"
#include "tessera/server/frame_broker.hpp"
#include "tessera/server/frame_hub.hpp"
#include "tessera/server/frame_stream.hpp"
#include "tessera/server/gzip.hpp"
#include "tessera/server/key_table.hpp"
#include "tessera/server/protocol.hpp"
#include "tessera/v1/service.pb.h"

namespace tessera::server {
namespace v1 = tessera::v1;
namespace pb = google::protobuf;
namespace fs = std::filesystem;
using json = nlohmann::json;

void ApiCounters::count(int status) {
    std::lock_guard lock(mutex_);
    ++counts_[status];
}

void ApiCounters::count_grpc(const std::string& code) {
    std::lock_guard lock(mutex_);
    ++grpc_counts_[code];
}

std::map<int, std::uint64_t> ApiCounters::by_status() const {
    std::lock_guard lock(mutex_);
    return counts_;
}

std::map<std::string, std::uint64_t> ApiCounters::grpc_by_code() const {
    std::lock_guard lock(mutex_);
    return grpc_counts_;
}

namespace {

// The broker of a link, which a control link must have.
FrameBroker& broker_of(const ControlLink& link) {
    if (!link.frames) throw std::invalid_argument("routes: a control link without a frame broker");
    return *link.frames;
}

}  // namespace

Routes::Impl::Impl(RoutesOptions o, const ApiCounters& c)
    : options(std::move(o)),
      counters(c),
      control(options.control),
      frames(broker_of(options.control)) {
    if (!options.keys) throw std::invalid_argument("routes: no key table to judge tokens by");
    plain["/healthz"] = [this](const RequestContext&) { return healthz(); };
    plain["/metrics"] = [this](const RequestContext&) { return metrics(); };
    // Served by stream(); a server without streams says so.
    for (const char* path : {"/v1/sessions/{id}/ws", "/v1/sessions/{id}/stream.mjpeg"}) {
        plain[path] = [path](const RequestContext&) -> HttpResponse {
            throw ApiError(ApiCode::unimplemented, 501,
                           fmt::format("{}: no streams on this server", path));
        };
    }
    table = {
        {"GET", "/healthz", "", 200},
        {"GET", "/metrics", "", 200},
        {"POST", "/v1/applications", "tessera.v1.Applications/CreateApplication", 201},
        {"GET", "/v1/applications", "tessera.v1.Applications/ListApplications", 200},
        {"GET", "/v1/nodes", "tessera.v1.Nodes/ListNodes", 200},
        {"POST", "/v1/reservations", "tessera.v1.Reservations/CreateReservation", 201},
        {"GET", "/v1/reservations", "tessera.v1.Reservations/ListReservations", 200},
        {"DELETE", "/v1/reservations/{id}", "tessera.v1.Reservations/DeleteReservation", 200},
        {"POST", "/v1/sessions", "tessera.v1.Sessions/CreateSession", 201},
        {"GET", "/v1/sessions", "tessera.v1.Sessions/ListSessions", 200},
        {"GET", "/v1/sessions/{id}", "tessera.v1.Sessions/GetSession", 200},
        {"DELETE", "/v1/sessions/{id}", "tessera.v1.Sessions/DeleteSession", 200},
        {"POST", "/v1/sessions/{id}/frames", "tessera.v1.Sessions/RenderFrames", 200},
        {"PUT", "/v1/sessions/{id}/camera", "tessera.v1.Sessions/SetCamera", 200},
        {"GET", "/v1/sessions/{id}/frame.png", "tessera.v1.Sessions/GetFrame", 200},
        {"GET", "/v1/sessions/{id}/frame.jpg", "tessera.v1.Sessions/GetFrame", 200},
        {"GET", "/v1/sessions/{id}/stats", "tessera.v1.Sessions/GetStats", 200},
        {"GET", "/v1/sessions/{id}/ws", "", 101},
        {"GET", "/v1/sessions/{id}/stream.mjpeg", "", 200},
        {"GET", "/v1/samples", "tessera.v1.Samples/ListSamples", 200},
    };
    add<v1::CreateApplicationRequest>("tessera.v1.Applications/CreateApplication",
                                      &Impl::create_application);
    add<v1::ListApplicationsRequest>("tessera.v1.Applications/ListApplications",
                                     &Impl::list_applications);
    add<v1::CreateReservationRequest>("tessera.v1.Reservations/CreateReservation",
                                      &Impl::create_reservation);
    add<v1::ListReservationsRequest>("tessera.v1.Reservations/ListReservations",
                                     &Impl::list_reservations);
    add<v1::DeleteReservationRequest>("tessera.v1.Reservations/DeleteReservation",
                                      &Impl::delete_reservation);
    add<v1::ListNodesRequest>("tessera.v1.Nodes/ListNodes", &Impl::list_nodes);
    add<v1::ListSamplesRequest>("tessera.v1.Samples/ListSamples", &Impl::list_samples);
    add<v1::CreateSessionRequest>("tessera.v1.Sessions/CreateSession", &Impl::create_session);
    add<v1::ListSessionsRequest>("tessera.v1.Sessions/ListSessions", &Impl::list_sessions);
    add<v1::GetSessionRequest>("tessera.v1.Sessions/GetSession", &Impl::get_session);
    add<v1::DeleteSessionRequest>("tessera.v1.Sessions/DeleteSession", &Impl::delete_session);
    add<v1::RenderFramesRequest>("tessera.v1.Sessions/RenderFrames", &Impl::render_frames);
    add<v1::SetCameraRequest>("tessera.v1.Sessions/SetCamera", &Impl::set_camera);
    add<v1::GetFrameRequest>("tessera.v1.Sessions/GetFrame", &Impl::get_frame);
    add<v1::GetStatsRequest>("tessera.v1.Sessions/GetStats", &Impl::get_stats);
    add_stream<v1::WatchFramesRequest>("tessera.v1.Sessions/WatchFrames", &Impl::watch_frames);
    add_stream<v1::WatchSessionRequest>("tessera.v1.Sessions/WatchSession", &Impl::watch_session);
}

// One control message on behalf of the caller (an empty credential:
// the server itself, for the open endpoints).
v1::AgentMessage Routes::Impl::call(const Bearer& caller,
                                    const std::function<void(v1::AgentMessage&)>& fill) const {
    v1::AgentMessage message;
    fill(message);
    message.set_credential(caller.credential);
    if (!caller.deadline || *caller.deadline >= options.control_timeout) {
        return control.call(std::move(message), options.control_timeout);
    }
    const auto asked = std::chrono::steady_clock::now();
    try {
        return control.call(std::move(message), *caller.deadline);
    } catch (const ApiError& e) {
        if (e.code() != ApiCode::unavailable ||
            std::chrono::steady_clock::now() - asked < *caller.deadline) {
            throw;
        }
        throw ApiError(ApiCode::deadline_exceeded,
                       fmt::format("the caller's deadline, {} ms: no answer within it ({})",
                                   caller.deadline->count(), e.what()));
    }
}

// The caller a bearer token names, judged before any part of the
// request is parsed: an unknown token learns nothing of its request's
// faults, and costs a hash and a lookup.
Bearer Routes::Impl::judged(std::string credential) const {
    auto judgement = options.keys->judge(credential);
    if (!judgement.caller) {
        throw ApiError(ApiCode::unauthenticated,
                       "Authorization: the bearer token is neither an application's API key "
                       "nor the admin token");
    }
    return {std::move(credential), std::move(*judgement.caller), std::nullopt};
}

// The bearer token of the Authorization header. `access_token` in the
// query is refused here: it ends up in logs and proxies' histories, so
// only the stream routes, which a browser opens without headers, take it.
std::string Routes::Impl::credential_of(const HttpRequest& request, const Target& target) {
    for (const auto& [key, value] : target.query) {
        if (key == "access_token") {
            throw ApiError(ApiCode::invalid_argument,
                           "access_token: taken only by the stream routes (/ws, "
                           "/stream.mjpeg); send the key as \"Authorization: Bearer <key>\"",
                           "access_token");
        }
    }
    return bearer_token(request.authorization);
}

// The bearer token of the Authorization header, or else of the
// `access_token` query parameter (RFC 6750), which a browser's
// WebSocket or <img> can send where it cannot set a header; taken out
// of the query.
std::string Routes::Impl::stream_credential(const HttpRequest& request, Target& target) {
    std::string token;
    for (auto it = target.query.begin(); it != target.query.end();) {
        if (it->first == "access_token") {
            token = it->second;
            it = target.query.erase(it);
        } else {
            ++it;
        }
    }
    if (!request.authorization.empty() || token.empty()) {
        return bearer_token(request.authorization);
    }
    return token;
}

HttpResponse Routes::Impl::healthz() const {
    // Serving means the control loop answers, not only this thread.
    call(Bearer{}, [](v1::AgentMessage& m) { m.mutable_status_request(); });
    return {200, "application/json", {}, R"({"status":"serving"})"};
}

// The metrics count every application's sessions and requests: the
// admin token or the metrics token reads them, no application key.
void Routes::Impl::authorize_metrics(const HttpRequest& request, const Target& target) const {
    const auto judgement = options.keys->judge(credential_of(request, target));
    if (judgement.metrics) return;
    if (judgement.caller) {
        throw ApiError(ApiCode::permission_denied,
                       "/metrics: only the admin token or the metrics token may read it, not " +
                           judgement.caller->describe());
    }
    throw ApiError(ApiCode::unauthenticated,
                   "Authorization: expected the admin token or the metrics token");
}

HttpResponse Routes::Impl::metrics() const {
    const auto status = call(Bearer{}, [](v1::AgentMessage& m) { m.mutable_status_request(); });
    const auto list = sessions(Bearer{}, false);
    std::map<std::string, int> by_state{
        {"queued", 0}, {"starting", 0}, {"running", 0}, {"failed", 0}, {"closed", 0}};
    std::uint64_t frames_done = 0;
    std::string text;
    text += "# HELP tessera_sessions Sessions by state.\n# TYPE tessera_sessions gauge\n";
    for (const auto& info : list) {
        ++by_state[state_name(info.state())];
        frames_done += info.frames_done();
    }
    for (const auto& [state, n] : by_state) {
        text += fmt::format("tessera_sessions{{state=\"{}\"}} {}\n", state, n);
    }
    text +=
        "# HELP tessera_frames_done_total Frames every render client reported done.\n"
        "# TYPE tessera_frames_done_total counter\n";
    text += fmt::format("tessera_frames_done_total {}\n", frames_done);
    text +=
        "# HELP tessera_frame_seconds Each session's last frame, from issue to its last "
        "report.\n# TYPE tessera_frame_seconds gauge\n";
    for (const auto& info : list) {
        if (!info.has_last_frame()) continue;
        text += fmt::format("tessera_frame_seconds{{session=\"{}\"}} {}\n", info.session_id(),
                            info.last_frame().seconds());
    }
    int busy = 0, free = 0;
    for (const auto& agent : status.status_reply().agents()) {
        if (agent.state() != v1::AGENT_STATE_ALIVE) continue;
        for (const auto& pipe : agent.pipes()) (pipe.busy() ? busy : free) += 1;
    }
    text += "# HELP tessera_pipes Pipes of alive nodes.\n# TYPE tessera_pipes gauge\n";
    text += fmt::format("tessera_pipes{{state=\"busy\"}} {}\ntessera_pipes{{state=\"free\"}} {}\n",
                        busy, free);
    text += fmt::format(
        "# HELP tessera_frame_feeds Frame feeds of viewers: one per session and format.\n"
        "# TYPE tessera_frame_feeds gauge\ntessera_frame_feeds {}\n",
        hub.feeds());
    text += fmt::format(
        "# HELP tessera_frame_requests_waiting Frame requests waiting for a newer frame.\n"
        "# TYPE tessera_frame_requests_waiting gauge\ntessera_frame_requests_waiting {}\n",
        waiting_frames.load());
    text +=
        "# HELP tessera_http_requests_total HTTP responses by status.\n"
        "# TYPE tessera_http_requests_total counter\n";
    for (const auto& [code, n] : counters.by_status()) {
        text += fmt::format("tessera_http_requests_total{{code=\"{}\"}} {}\n", code, n);
    }
    text +=
        "# HELP tessera_grpc_requests_total gRPC calls by status code.\n"
        "# TYPE tessera_grpc_requests_total counter\n";
    for (const auto& [code, n] : counters.grpc_by_code()) {
        text += fmt::format("tessera_grpc_requests_total{{code=\"{}\"}} {}\n", code, n);
    }
    return {200, "text/plain; version=0.0.4", {}, text};
}

void Routes::Impl::parse_binary(pb::Message& message, const std::string& body) {
    if (!message.ParseFromString(body)) {
        throw ApiError(
            ApiCode::invalid_argument,
            fmt::format("body: not a {} in binary protobuf", message.GetDescriptor()->full_name()));
    }
}

HttpResponse Routes::Impl::respond(const Route& route, const std::string& rpc,
                                   const std::map<std::string, std::string>& params, Target target,
                                   const HttpRequest& request, const RequestContext& context,
                                   bool rest) const {
    if (route.path == "/metrics") authorize_metrics(request, target);
    if (route.rpc.empty()) return plain.at(route.path)(context);
    const Method& method = methods.at(rpc);
    std::unique_ptr<pb::Message> message(method.prototype->New());
    auto fixed = params;
    // The REST form names a frame's format in the path.
    if (rest && route.path.ends_with("/frame.png")) fixed["format"] = "png";
    if (rest && route.path.ends_with("/frame.jpg")) fixed["format"] = "jpeg";
    const Codec codec = rest ? Codec::json : connect_codec(request);
    // Who asks before what: a request without a key learns nothing
    // about its body's faults.
    Bearer caller = judged(credential_of(request, target));
    std::string inflated;
    const std::string* body = &request.body;
    if (!rest) {
        caller.deadline = connect_deadline(request);
        if (connect_compressed(request)) {
            inflated = gunzip(request.body, options.body_limit);
            body = &inflated;
        }
    }
    if (codec == Codec::proto) {
        parse_binary(*message, *body);
    } else {
        fill_request(*message, *body, fixed, target.query);
    }
    const Reply reply = method.call(caller, *message);
    if (rest) {
        if (const auto* frame = dynamic_cast<const v1::GetFrameResponse*>(reply.get())) {
            return {
                route.status,
                frame->content_type(),
                {{"Tessera-Frame", std::to_string(frame->frame())}, {"Cache-Control", "no-store"}},
                frame->image()};
        }
    }
    if (rest) return {route.status, "application/json", {}, to_json(*reply)};
    // The Connect protocol answers success with 200 only, in the codec
    // asked in, compressed where the client takes gzip and it pays; its
    // errors are JSON whatever the codec.
    HttpResponse out{200,
                     codec == Codec::proto ? "application/proto" : "application/json",
                     {},
                     codec == Codec::proto ? reply->SerializeAsString() : to_json(*reply)};
    if (out.body.size() >= min_compressed_body && takes_gzip(request.accept_encoding)) {
        out.body = gzip(out.body);
        out.headers.emplace_back("Content-Encoding", "gzip");
    }
    return out;
}

HttpResponse Routes::Impl::dispatch(const HttpRequest& request,
                                    const RequestContext& context) const {
    const Target target = parse_target(request.target);
    std::vector<std::string> allowed;
    for (const auto& route : table) {
        const auto params = match(route.path, target.path);
        if (!params) continue;
        if (route.method != request.method) {
            allowed.push_back(route.method);
            continue;
        }
        return respond(route, route.rpc, *params, target, request, context, true);
    }
    const std::string prefix = "/tessera.v1.";
    if (target.path.rfind(prefix, 0) == 0) {
        const std::string rpc = target.path.substr(1);
        if (auto web = grpc_web_unary(request, rpc)) return *web;
        if (streams.count(rpc)) {
            throw ApiError(ApiCode::unimplemented, 415,
                           fmt::format("{}: a server stream; POST it with Content-Type "
                                       "application/connect+proto or application/connect+json "
                                       "(the Connect protocol's streams), or call it over gRPC",
                                       rpc));
        }
        if (methods.count(rpc)) {
            if (request.method == "GET" && without_side_effects(rpc)) {
                const Route connect{"GET", target.path, rpc, 200};
                return respond(connect, rpc, {}, {target.path, {}}, connect_get(request, target),
                               context, false);
            }
            if (request.method != "POST") {
                throw ApiError(ApiCode::unimplemented, 405,
                               fmt::format("{} {}: expected POST{}", request.method, target.path,
                                           without_side_effects(rpc) ? " or GET" : ""));
            }
            if (!target.query.empty()) {
                throw ApiError(
                    ApiCode::invalid_argument,
                    fmt::format("{}: the Connect form takes no query parameters", target.path));
            }
            const Route connect{"POST", target.path, rpc, 200};
            return respond(connect, rpc, {}, target, request, context, false);
        }
    }
    if (!allowed.empty()) {
        std::string list;
        for (const auto& m : allowed) list += (list.empty() ? "" : ", ") + m;
        HttpResponse response =
            error(ApiError(ApiCode::unimplemented, 405,
                           fmt::format("{} {}: expected {}", request.method, target.path, list)));
        response.headers.emplace_back("Allow", list);
        return response;
    }
    if (request.method == "GET" && !options.web.empty()) {
        if (auto page = web_file(target.path)) return *page;
    }
    throw ApiError(ApiCode::not_found, fmt::format("no route {} {}", request.method, target.path));
}

// A file of the web page: "/" is its index.html; other paths name files
// of the folder itself, plain names only, never a path out of it.
std::optional<HttpResponse> Routes::Impl::web_file(const std::string& path) const {
    static const std::regex file_name(R"(/([A-Za-z0-9][A-Za-z0-9_-]*\.(html|js|css|svg|png|ico)))");
    std::smatch m;
    std::string name;
    if (path == "/") {
        name = "index.html";
    } else if (std::regex_match(path, m, file_name)) {
        name = m[1].str();
    } else {
        return std::nullopt;
    }
    const fs::path file = options.web / name;
    if (!fs::is_regular_file(file)) return std::nullopt;
    static const std::map<std::string, std::string> types{{".html", "text/html; charset=utf-8"},
                                                          {".js", "text/javascript; charset=utf-8"},
                                                          {".css", "text/css; charset=utf-8"},
                                                          {".svg", "image/svg+xml"},
                                                          {".png", "image/png"},
                                                          {".ico", "image/x-icon"}};
    return HttpResponse{200,
                        types.at(file.extension().string()),
                        {{"Cache-Control", "no-cache"}},
                        read_file(file, "web")};
}

HttpResponse Routes::Impl::error(const ApiError& e) {
    const auto response = to_error_response(e);
    return {response.status, "application/json", {}, response.body};
}

Routes::Routes(RoutesOptions options, const ApiCounters& counters)
    : impl_(std::make_unique<Impl>(std::move(options), counters)) {}

Routes::~Routes() = default;

const std::vector<Route>& Routes::table() const { return impl_->table; }

bool Routes::serving() const {
    try {
        (void)impl_->healthz();
        return true;
    } catch (const std::exception&) {
        return false;
    }
}

std::string Routes::unary(const std::string& rpc, const std::string& credential,
                          std::optional<std::chrono::milliseconds> deadline,
                          const std::string& request) const {
    const auto method = impl_->methods.find(rpc);
    if (method == impl_->methods.end()) {
        throw ApiError(ApiCode::unimplemented, fmt::format("{}: no such method", rpc));
    }
    Bearer caller = impl_->judged(credential);
    caller.deadline = deadline;
    std::unique_ptr<pb::Message> message(method->second.prototype->New());
    Impl::parse_binary(*message, request);
    return method->second.call(caller, *message)->SerializeAsString();
}

void Routes::server_stream(const std::string& rpc, const std::string& credential,
                           const std::string& request, const StreamCall& call) const {
    const auto method = impl_->streams.find(rpc);
    if (method == impl_->streams.end()) {
        throw ApiError(ApiCode::unimplemented, fmt::format("{}: no such stream", rpc));
    }
    const Bearer caller = impl_->judged(credential);
    std::unique_ptr<pb::Message> message(method->second.prototype->New());
    Impl::parse_binary(*message, request);
    method->second.call(caller, *message, call);
}

void Routes::shutdown() {
    impl_->control.shutdown();
    impl_->frames.shutdown();
}

std::optional<StreamAnswer> Routes::stream(const HttpRequest& request,
                                           const RequestContext&) const {
    return impl_->stream(request);
}

HttpResponse Routes::handle(const HttpRequest& request, const RequestContext& context) const {
    try {
        return impl_->dispatch(request, context);
    } catch (...) {
        const auto response = to_error_response(std::current_exception());
        HttpResponse out{response.status, "application/json", {}, response.body};
        // Unavailable is a moment's state: a client may ask again soon.
        if (out.status == 503) out.headers.emplace_back("Retry-After", "1");
        return out;
    }
}

}  // namespace tessera::server
