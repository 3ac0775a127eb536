// gRPC-Web on the HTTP port (https://github.com/grpc/grpc/blob/master/doc/PROTOCOL-WEB.md),
// both forms: binary (`application/grpc-web`, `+proto`) and text
// (`application/grpc-web-text`, `+proto`: the same frames in base64); one
// message frame in, compressed (grpc-encoding: gzip) or not; message
// frames out, then the trailers as a frame of their own (grpc-status,
// grpc-message), with HTTP 200 also for errors. Unary calls answer at once,
// streams as they go.
#include <fmt/format.h>
#include <sodium.h>

#include "length_prefixed.hpp"
#include "routes_impl.hpp"
#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace {

constexpr char trailers_frame = char(0x80);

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

// The two forms of gRPC-Web: frames as they are, or in base64 (for
// clients that can read a response only as text).
enum class Form { binary, text };

std::optional<Form> form_of(const HttpRequest& request, const std::string& media) {
    if (request.method != "POST") return std::nullopt;
    if (media == "application/grpc-web" || media == "application/grpc-web+proto") {
        return Form::binary;
    }
    if (media == "application/grpc-web-text" || media == "application/grpc-web-text+proto") {
        return Form::text;
    }
    return std::nullopt;
}

std::string content_type(Form form) {
    return form == Form::text ? "application/grpc-web-text+proto" : "application/grpc-web+proto";
}

// The text form writes each frame as base64 of its own, padded, as the
// protocol allows, so that a stream's frames go out as they are made.
std::string written(Form form, const std::string& bytes) {
    if (form == Form::binary) return bytes;
    std::string text(sodium_base64_encoded_len(bytes.size(), sodium_base64_VARIANT_ORIGINAL), '\0');
    sodium_bin2base64(text.data(), text.size(),
                      reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(),
                      sodium_base64_VARIANT_ORIGINAL);
    text.pop_back();  // the terminating NUL
    return text;
}

// A text form's body: base64, as one run or as padded runs one after the
// other.
std::string read(Form form, const std::string& body) {
    if (form == Form::binary) return body;
    std::string bytes(body.size(), '\0');
    std::size_t filled = 0;
    const char* next = body.data();
    const char* const end = body.data() + body.size();
    while (next != end) {
        std::size_t length = 0;
        const char* stop = nullptr;
        if (sodium_base642bin(reinterpret_cast<unsigned char*>(bytes.data() + filled),
                              bytes.size() - filled, next, std::size_t(end - next), "\r\n", &length,
                              &stop, sodium_base64_VARIANT_ORIGINAL) != 0 ||
            stop == next) {
            throw ApiError(ApiCode::invalid_argument,
                           fmt::format("body: not base64 at byte {} (application/grpc-web-text)",
                                       next - body.data()));
        }
        filled += length;
        next = stop;
    }
    bytes.resize(filled);
    return bytes;
}

// The message of the request's one frame, inflated where it is compressed.
std::string message_of(const HttpRequest& request, Form form, std::size_t limit) {
    const auto one = one_length_prefixed(read(form, request.body));
    if (!one || (one->flags & trailers_frame)) {
        throw ApiError(ApiCode::invalid_argument,
                       "body: expected one gRPC-Web message frame (a flags byte, the message's "
                       "length in 4 bytes, the message)");
    }
    return tessera::server::message_of(*one, request.grpc_encoding, "grpc-encoding", limit);
}

}  // namespace

std::optional<HttpResponse> Routes::Impl::grpc_web_unary(const HttpRequest& request,
                                                         const std::string& rpc) const {
    const auto form = form_of(request, media_type(request));
    if (!form) return std::nullopt;
    HttpResponse out{200, content_type(*form), {}, {}};
    try {
        const auto method = methods.find(rpc);
        if (method == methods.end()) {
            throw ApiError(ApiCode::unimplemented, fmt::format("{}: no such method", rpc));
        }
        // Who asks before what, as for every route.
        const Bearer caller = judged(credential_of(request, parse_target(request.target)));
        std::unique_ptr<pb::Message> message(method->second.prototype->New());
        parse_binary(*message, message_of(request, *form, options.body_limit));
        out.body =
            written(*form, frame(0, method->second.call(caller, *message)->SerializeAsString()) +
                               trailers(std::nullopt));
    } catch (...) {
        out.body = written(*form, trailers(api_error_of(std::current_exception())));
    }
    return out;
}

std::optional<StreamAnswer> Routes::Impl::grpc_web_stream(const HttpRequest& request) const {
    const Target target = parse_target(request.target);
    if (target.path.rfind("/tessera.v1.", 0) != 0) return std::nullopt;
    const auto method = streams.find(target.path.substr(1));
    const auto form = form_of(request, media_type(request));
    if (method == streams.end() || !form) return std::nullopt;
    StreamAnswer answer;
    answer.content_type = content_type(*form);
    try {
        const Bearer caller = judged(credential_of(request, target));
        std::shared_ptr<pb::Message> message(method->second.prototype->New());
        parse_binary(*message, message_of(request, *form, options.body_limit));
        answer.body = framed_stream(
            method->second, caller, std::move(message),
            [form = *form](const std::string& bytes) { return written(form, frame(0, bytes)); },
            [form = *form](const std::optional<ApiError>& error) {
                return written(form, trailers(error));
            });
    } catch (...) {
        answer.body = [end = written(*form, trailers(api_error_of(std::current_exception())))](
                          const StreamCall& client) { client.send(end); };
    }
    return answer;
}

}  // namespace tessera::server
