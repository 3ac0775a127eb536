// gRPC-Web on the HTTP port (https://github.com/grpc/grpc/blob/master/doc/PROTOCOL-WEB.md),
// its binary form: `application/grpc-web` or `application/grpc-web+proto`,
// one message frame in; message frames out, then the trailers as a frame of
// their own (grpc-status, grpc-message), with HTTP 200 also for errors.
// Unary calls answer at once, streams as they go.
#include <fmt/format.h>

#include "length_prefixed.hpp"
#include "routes_impl.hpp"
#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace {

constexpr char trailers_frame = char(0x80);
constexpr char compressed_frame = 0x01;

std::string frame(char flags, const std::string& data) { return length_prefixed(flags, data); }

// grpc-message is percent-encoded: bytes outside printable ASCII, and '%'.
std::string percent_encoded(const std::string& text) {
    std::string out;
    for (const unsigned char c : text) {
        if (c < 0x20 || c > 0x7e || c == '%') {
            out += fmt::format("%{:02X}", c);
        } else {
            out += char(c);
        }
    }
    return out;
}

// The trailers' frame: OK, or the error that ended the call.
std::string trailers(const std::optional<ApiError>& error) {
    if (!error) return frame(trailers_frame, "grpc-status: 0\r\n");
    return frame(trailers_frame,
                 fmt::format("grpc-status: {}\r\ngrpc-message: {}\r\n", grpc_number(error->code()),
                             percent_encoded(error->what())));
}

bool grpc_web(const HttpRequest& request, const std::string& media) {
    return request.method == "POST" &&
           (media == "application/grpc-web" || media == "application/grpc-web+proto");
}

// The message of the request's one frame.
std::string message_of(const std::string& body) {
    const auto one = one_length_prefixed(body);
    if (!one || (one->flags & trailers_frame)) {
        throw ApiError(ApiCode::invalid_argument,
                       "body: expected one gRPC-Web message frame (a flags byte, the message's "
                       "length in 4 bytes, the message)");
    }
    if (one->flags & compressed_frame) {
        throw ApiError(ApiCode::unimplemented,
                       "body: a compressed frame; this server takes messages uncompressed");
    }
    return one->data;
}

}  // namespace

std::optional<HttpResponse> Routes::Impl::grpc_web_unary(const HttpRequest& request,
                                                         const std::string& rpc) const {
    if (!grpc_web(request, media_type(request))) return std::nullopt;
    HttpResponse out{200, "application/grpc-web+proto", {}, {}};
    try {
        const auto method = methods.find(rpc);
        if (method == methods.end()) {
            throw ApiError(ApiCode::unimplemented, fmt::format("{}: no such method", rpc));
        }
        // Who asks before what, as for every route.
        const Bearer caller = judged(credential_of(request, parse_target(request.target)));
        std::unique_ptr<pb::Message> message(method->second.prototype->New());
        parse_binary(*message, message_of(request.body));
        out.body = frame(0, method->second.call(caller, *message)->SerializeAsString()) +
                   trailers(std::nullopt);
    } catch (...) {
        out.body = trailers(api_error_of(std::current_exception()));
    }
    return out;
}

std::optional<StreamAnswer> Routes::Impl::grpc_web_stream(const HttpRequest& request) const {
    const Target target = parse_target(request.target);
    if (target.path.rfind("/tessera.v1.", 0) != 0) return std::nullopt;
    const auto method = streams.find(target.path.substr(1));
    if (method == streams.end() || !grpc_web(request, media_type(request))) return std::nullopt;
    StreamAnswer answer;
    answer.content_type = "application/grpc-web+proto";
    try {
        const Bearer caller = judged(credential_of(request, target));
        std::shared_ptr<pb::Message> message(method->second.prototype->New());
        parse_binary(*message, message_of(request.body));
        answer.body = [caller, message, call = method->second.call](const StreamCall& client) {
            std::optional<ApiError> error;
            try {
                call(caller, *message,
                     StreamCall{
                         [&](const std::string& bytes) { return client.send(frame(0, bytes)); },
                         client.gone});
            } catch (...) {
                error = api_error_of(std::current_exception());
            }
            client.send(trailers(error));
        };
    } catch (...) {
        answer.body = [end = trailers(api_error_of(std::current_exception()))](
                          const StreamCall& client) { client.send(end); };
    }
    return answer;
}

}  // namespace tessera::server
