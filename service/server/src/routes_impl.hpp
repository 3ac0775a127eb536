// The routes' insides, shared by the files that hold each service's
// methods: the table, the control channel, the frame broker and hub, and
// the helpers more than one service uses. Private to the server library.
#pragma once

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "request_binding.hpp"
#include "tessera/server/api_error.hpp"
#include "tessera/server/frame_broker.hpp"
#include "tessera/server/frame_hub.hpp"
#include "tessera/server/http_control.hpp"
#include "tessera/server/http_routes.hpp"
#include "tessera/v1/service.pb.h"

namespace tessera::server {
namespace v1 = tessera::v1;
namespace pb = google::protobuf;

using Reply = std::unique_ptr<pb::Message>;

// A frame request waits this long for a frame unless it says otherwise.
inline constexpr std::uint32_t default_frame_wait_ms = 10000;

v1::Session to_api(const v1::SessionInfo& info);

std::string backend_name(v1::PipeBackend backend);

std::string read_file(const std::filesystem::path& file, const std::string& field);

// A sample's file under `folder`: names are plain words, never paths.
std::filesystem::path sample(const std::filesystem::path& folder, std::string name,
                             const std::string& extension, const std::string& field,
                             const char* kind);

// One frame request or watch, which may wait, counted in `waiting` for as
// long as it lives; throws unavailable when `most` are counted already.
class WaitingFrame {
public:
    WaitingFrame(std::atomic<int>& waiting, int most) : waiting_(waiting) {
        if (waiting_.fetch_add(1) >= most) {
            waiting_.fetch_sub(1);
            throw ApiError(ApiCode::unavailable,
                           fmt::format("{} frame requests and watches wait already, the most "
                                       "this server lets wait at once; ask again, or watch the "
                                       "session's stream (ws or stream.mjpeg)",
                                       most));
        }
    }
    ~WaitingFrame() { waiting_.fetch_sub(1); }
    WaitingFrame(const WaitingFrame&) = delete;
    WaitingFrame& operator=(const WaitingFrame&) = delete;

private:
    std::atomic<int>& waiting_;
};

struct Routes::Impl {
    RoutesOptions options;
    const ApiCounters& counters;
    ControlChannel control;
    // Where frames are taken: the control server's broker.
    FrameBroker& frames;
    // Subscribing changes the hub, which has its own lock; the routes'
    // methods stay const for the table.
    mutable FrameHub hub{frames};
    // Frame requests waiting for a newer frame now (see WaitingFrame).
    mutable std::atomic<int> waiting_frames{0};

    struct Method {
        const pb::Message* prototype;  // the request type
        std::function<Reply(const Bearer&, const pb::Message&)> call;
    };
    std::map<std::string, Method> methods;  // by rpc
    struct StreamMethod {
        const pb::Message* prototype;  // the request type
        std::function<void(const Bearer&, const pb::Message&, const StreamCall&)> call;
    };
    std::map<std::string, StreamMethod> streams;  // by rpc; served over gRPC only
    // REST routes of the plain endpoints: their own responses.
    std::map<std::string, std::function<HttpResponse(const RequestContext&)>> plain;  // by path
    std::vector<Route> table;

    template <typename Request, typename Response>
    void add(const std::string& rpc,
             Response (Impl::*handler)(const Bearer&, const Request&) const) {
        methods[rpc] = {&Request::default_instance(),
                        [this, handler](const Bearer& caller, const pb::Message& request) {
                            return Reply(std::make_unique<Response>(
                                (this->*handler)(caller, static_cast<const Request&>(request))));
                        }};
    }

    template <typename Request>
    void add_stream(const std::string& rpc,
                    void (Impl::*handler)(const Bearer&, const Request&, const StreamCall&) const) {
        streams[rpc] = {&Request::default_instance(),
                        [this, handler](const Bearer& caller, const pb::Message& request,
                                        const StreamCall& call) {
                            (this->*handler)(caller, static_cast<const Request&>(request), call);
                        }};
    }

    // ---- the table, the binding of a request to its method, the plain endpoints (http_routes.cpp)
    Impl(RoutesOptions o, const ApiCounters& c);

    // One control message on behalf of the caller (an empty credential:
    // the server itself, for the open endpoints), waited for at most
    // options.control_timeout.
    v1::AgentMessage call(const Bearer& caller,
                          const std::function<void(v1::AgentMessage&)>& fill) const;

    // The caller a bearer token names, judged before any part of the
    // request is parsed: an unknown token learns nothing of its request's
    // faults, and costs a hash and a lookup.
    Bearer judged(std::string credential) const;

    // The bearer token of the Authorization header. `access_token` in the
    // query is refused here: it ends up in logs and proxies' histories, so
    // only the stream routes, which a browser opens without headers, take it.
    static std::string credential_of(const HttpRequest& request, const Target& target);

    // The bearer token of the Authorization header, or else of the
    // `access_token` query parameter (RFC 6750), which a browser's
    // WebSocket or <img> can send where it cannot set a header; taken out
    // of the query.
    static std::string stream_credential(const HttpRequest& request, Target& target);
    HttpResponse healthz() const;

    // The metrics count every application's sessions and requests: the
    // admin token or the metrics token reads them, no application key.
    void authorize_metrics(const HttpRequest& request, const Target& target) const;
    HttpResponse metrics() const;

    HttpResponse respond(const Route& route, const std::string& rpc,
                         const std::map<std::string, std::string>& params, Target target,
                         const HttpRequest& request, const RequestContext& context,
                         bool rest) const;
    HttpResponse dispatch(const HttpRequest& request, const RequestContext& context) const;

    // A file of the web page: "/" is its index.html; other paths name files
    // of the folder itself, plain names only, never a path out of it.
    std::optional<HttpResponse> web_file(const std::string& path) const;
    static HttpResponse error(const ApiError& e);
    // A request message from its binary protobuf; invalid_argument if not one.
    static void parse_binary(pb::Message& message, const std::string& body);

    // How a Connect request's message and its answer are written.
    enum class Codec { json, proto };
    static Codec connect_codec(const HttpRequest& request);
    // invalid_argument unless the request's Connect-Protocol-Version is
    // none or 1.
    static void check_connect_version(const HttpRequest& request);
    static std::optional<std::chrono::milliseconds> connect_deadline(const HttpRequest& request);
    static bool connect_compressed(const HttpRequest& request);
    static bool without_side_effects(const std::string& rpc);
    static HttpRequest connect_get(const HttpRequest& request, const Target& target);
    static bool takes_gzip(const std::string& accept_encoding);
    // The media type of a request's Content-Type, lower case, without
    // parameters.
    static std::string media_type(const HttpRequest& request);
    // A Connect server stream: the answer of a POST of a stream rpc in
    // application/connect+proto or +json, its messages and its end in
    // envelopes; nothing for any other request.
    std::optional<StreamAnswer> connect_stream(const HttpRequest& request) const;

    // The body of a stream over HTTP (the Connect protocol's, gRPC-Web's):
    // `method` called for `caller` with `message`, each of its messages
    // written as `frame` makes it, then its end as `end` makes it of the
    // error that ended it, or of none (watch_routes.cpp).
    using Body = std::function<void(const StreamCall&)>;
    static Body framed_stream(const StreamMethod& method, const Bearer& caller,
                              std::shared_ptr<const pb::Message> message,
                              std::function<std::string(const std::string&)> frame,
                              std::function<std::string(const std::optional<ApiError>&)> end);

    // ---- gRPC-Web on the HTTP port (grpc_web.cpp) --------------------------------------------
    // A unary call in gRPC-Web, or nothing for another form.
    std::optional<HttpResponse> grpc_web_unary(const HttpRequest& request,
                                               const std::string& rpc) const;
    // A server stream in gRPC-Web, or nothing for another request.
    std::optional<StreamAnswer> grpc_web_stream(const HttpRequest& request) const;
    // Below this, gzip costs more than the bytes it saves.
    static constexpr std::size_t min_compressed_body = 1024;

    // ---- the Sessions service and the samples (session_routes.cpp) -----------------------------
    std::vector<v1::SessionInfo> sessions(const Bearer& caller, bool history) const;
    v1::SessionInfo session(const Bearer& caller, const std::string& id, bool history) const;

    v1::ListSamplesResponse list_samples(const Bearer& caller, const v1::ListSamplesRequest&) const;
    v1::Session create_session(const Bearer& caller, const v1::CreateSessionRequest& r) const;

    v1::ListSessionsResponse list_sessions(const Bearer& caller,
                                           const v1::ListSessionsRequest&) const;
    v1::Session get_session(const Bearer& caller, const v1::GetSessionRequest& r) const;
    v1::Session delete_session(const Bearer& caller, const v1::DeleteSessionRequest& r) const;
    v1::Session render_frames(const Bearer& caller, const v1::RenderFramesRequest& r) const;
    v1::SetCameraResponse set_camera(const Bearer& caller, const v1::SetCameraRequest& r) const;
    v1::SessionStats get_stats(const Bearer& caller, const v1::GetStatsRequest& r) const;
    void watch_session(const Bearer& caller, const v1::WatchSessionRequest& r,
                       const StreamCall& call) const;

    // ---- frames: a frame request, the streams (frame_routes.cpp) -------------------------------
    std::optional<StreamAnswer> stream(const HttpRequest& request) const;
    static FrameFormat format_of(const std::string& text, const std::string& field);
    // The format a frame request or watch names by its `format` (png, the
    // default, or jpeg) and `quality` (jpeg: 1 to 100; 0: 90);
    // invalid_argument naming the field otherwise.
    static FrameFormat requested_format(const std::string& format, std::uint32_t quality);
    v1::GetFrameResponse get_frame(const Bearer& caller, const v1::GetFrameRequest& r) const;
    void watch_frames(const Bearer& caller, const v1::WatchFramesRequest& r,
                      const StreamCall& call) const;
    // The report of `frame` of session `id`, or, where it is still on its
    // way, of the newest frame before it; none before the first report.
    std::optional<v1::FrameReportSummary> report_of(const Bearer& caller, const std::string& id,
                                                    std::uint64_t frame) const;

    // ---- applications, reservations and nodes (account_routes.cpp) -----------------------------

    v1::Application create_application(const Bearer& caller,
                                       const v1::CreateApplicationRequest& r) const;

    v1::ListApplicationsResponse list_applications(const Bearer& caller,
                                                   const v1::ListApplicationsRequest&) const;

    v1::Reservation create_reservation(const Bearer& caller,
                                       const v1::CreateReservationRequest& r) const;

    v1::ListReservationsResponse list_reservations(const Bearer& caller,
                                                   const v1::ListReservationsRequest&) const;

    v1::Reservation delete_reservation(const Bearer& caller,
                                       const v1::DeleteReservationRequest& r) const;
    v1::ListNodesResponse list_nodes(const Bearer& caller, const v1::ListNodesRequest&) const;
};

}  // namespace tessera::server
