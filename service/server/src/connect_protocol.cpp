// The Connect protocol's unary form, as the routes read it: the codec of
// a request (JSON or binary protobuf) and its protocol version, its
// timeout, its compression both ways, and the GET form of the methods
// without side effects (https://connectrpc.com/docs/protocol).
#include <fmt/format.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/message.h>
#include <sodium.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "length_prefixed.hpp"
#include "routes_impl.hpp"
#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace pb = google::protobuf;

void Routes::Impl::check_connect_version(const HttpRequest& request) {
    if (!request.connect_protocol_version.empty() && request.connect_protocol_version != "1") {
        throw ApiError(ApiCode::invalid_argument,
                       fmt::format("Connect-Protocol-Version: got \"{}\", expected 1",
                                   request.connect_protocol_version));
    }
}

// The codec of a Connect unary request: its Content-Type's media type
// (none: JSON, as curl sends it), under protocol version 1.
Routes::Impl::Codec Routes::Impl::connect_codec(const HttpRequest& request) {
    check_connect_version(request);
    const std::string media = media_type(request);
    if (media.empty() || media == "application/json") return Codec::json;
    if (media == "application/proto") return Codec::proto;
    // What curl -d sends unless told otherwise.
    const bool form = media == "application/x-www-form-urlencoded";
    throw ApiError(ApiCode::unimplemented, 415,
                   fmt::format("Content-Type: got \"{}\", expected application/json or "
                               "application/proto{}",
                               request.content_type,
                               form ? " (curl -d sends a form unless given -H 'Content-Type: "
                                      "application/json')"
                                    : ""));
}

std::string Routes::Impl::media_type(const HttpRequest& request) {
    std::string media = request.content_type.substr(0, request.content_type.find(';'));
    media.erase(media.find_last_not_of(" \t") + 1);
    std::transform(media.begin(), media.end(), media.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return media;
}

namespace {

// A Connect envelope's flags.
constexpr char end_of_stream = 0x02;

std::string envelope(char flags, const std::string& data) { return length_prefixed(flags, data); }

// The end of a Connect stream: `{}`, or the error that ended it.
std::string end_of(const std::optional<ApiError>& error) {
    nlohmann::json end = nlohmann::json::object();
    if (error) end["error"] = {{"code", code_name(error->code())}, {"message", error->what()}};
    return envelope(end_of_stream,
                    end.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

}  // namespace

std::optional<StreamAnswer> Routes::Impl::connect_stream(const HttpRequest& request) const {
    const Target target = parse_target(request.target);
    if (target.path.rfind("/tessera.v1.", 0) != 0) return std::nullopt;
    const std::string rpc = target.path.substr(1);
    const auto method = streams.find(rpc);
    const std::string media = media_type(request);
    const bool json = media == "application/connect+json";
    if (method == streams.end() || (!json && media != "application/connect+proto")) {
        return std::nullopt;
    }
    StreamAnswer answer;
    answer.content_type = media;
    // A stream's errors, also those before its first message, are its end
    // (HTTP 200), as the protocol has them.
    try {
        check_connect_version(request);
        // Who asks before what, as for every route.
        const Bearer caller = judged(credential_of(request, target));
        const auto one = one_length_prefixed(request.body);
        if (!one || (one->flags & end_of_stream)) {
            throw ApiError(ApiCode::invalid_argument,
                           "body: expected one Connect envelope (a flags byte, the message's "
                           "length in 4 bytes, the message)");
        }
        std::shared_ptr<pb::Message> message(method->second.prototype->New());
        const std::string data = message_of(*one, request.connect_content_encoding,
                                            "Connect-Content-Encoding", options.body_limit);
        if (json) {
            fill_request(*message, data, {}, {});
        } else {
            parse_binary(*message, data);
        }
        std::string name = rpc;
        std::replace(name.begin(), name.end(), '/', '.');
        // The stream's messages come in binary protobuf; JSON is written
        // from their type.
        const pb::Message* response = pb::MessageFactory::generated_factory()->GetPrototype(
            pb::DescriptorPool::generated_pool()->FindMethodByName(name)->output_type());
        answer.body = framed_stream(
            method->second, caller, std::move(message),
            [json, response](const std::string& bytes) {
                if (!json) return envelope(0, bytes);
                std::unique_ptr<pb::Message> out(response->New());
                out->ParseFromString(bytes);
                return envelope(0, to_json(*out));
            },
            end_of);
    } catch (...) {
        answer.body = [end = end_of(api_error_of(std::current_exception()))](
                          const StreamCall& client) { client.send(end); };
    }
    return answer;
}

// Connect-Timeout-Ms: at most 10 digits, a positive number.
std::optional<std::chrono::milliseconds> Routes::Impl::connect_deadline(
    const HttpRequest& request) {
    const std::string& text = request.connect_timeout_ms;
    if (text.empty()) return std::nullopt;
    const bool digits = text.size() <= 10 && std::all_of(text.begin(), text.end(), [](char c) {
                            return c >= '0' && c <= '9';
                        });
    const long long ms = digits ? std::stoll(text) : 0;
    if (ms == 0) {
        throw ApiError(ApiCode::invalid_argument,
                       fmt::format("Connect-Timeout-Ms: got \"{}\", expected 1 to 10 digits, "
                                   "a number of milliseconds above 0",
                                   text));
    }
    return std::chrono::milliseconds(ms);
}

// Whether the rpc is marked as having no side effects, which the
// Connect protocol lets a client call with GET.
bool Routes::Impl::without_side_effects(const std::string& rpc) {
    std::string name = rpc;
    std::replace(name.begin(), name.end(), '/', '.');
    const auto* method = pb::DescriptorPool::generated_pool()->FindMethodByName(name);
    return method && method->options().idempotency_level() == pb::MethodOptions::NO_SIDE_EFFECTS;
}

// A Connect GET as the POST it stands for: `message` (URL-safe base64
// where `base64=1`) the body, `encoding` its codec, `compression` its
// Content-Encoding, `connect` the protocol version; nothing else.
HttpRequest Routes::Impl::connect_get(const HttpRequest& request, const Target& target) {
    HttpRequest out{"POST", target.path, {}, request.authorization};
    out.accept_encoding = request.accept_encoding;
    out.connect_timeout_ms = request.connect_timeout_ms;
    std::optional<std::string> message, encoding;
    bool base64 = false;
    for (const auto& [key, value] : target.query) {
        if (key == "message") {
            message = value;
        } else if (key == "encoding") {
            encoding = value;
        } else if (key == "base64") {
            base64 = value == "1";
        } else if (key == "compression") {
            out.content_encoding = value;
        } else if (key == "connect") {
            if (value != "v1") {
                throw ApiError(ApiCode::invalid_argument,
                               fmt::format("connect: got \"{}\", expected v1", value));
            }
            out.connect_protocol_version = "1";
        } else {
            throw ApiError(ApiCode::invalid_argument,
                           fmt::format("{}: not a query parameter of a Connect GET (message, "
                                       "encoding, base64, compression, connect)",
                                       key));
        }
    }
    if (!encoding) {
        throw ApiError(ApiCode::invalid_argument,
                       "encoding: a Connect GET names its codec, json or proto");
    }
    out.content_type = "application/" + *encoding;
    if (message && base64) {
        std::string bytes(message->size(), '\0');
        std::size_t length = 0;
        const char* end = nullptr;
        if (sodium_base642bin(reinterpret_cast<unsigned char*>(bytes.data()), bytes.size(),
                              message->data(), message->size(), "=", &length, &end,
                              sodium_base64_VARIANT_URLSAFE_NO_PADDING) != 0 ||
            end != message->data() + message->size()) {
            throw ApiError(ApiCode::invalid_argument, "message: not URL-safe base64");
        }
        bytes.resize(length);
        out.body = std::move(bytes);
    } else if (message) {
        out.body = *message;
    }
    return out;
}

// Whether a Connect request's body is gzip; identity or none: not. Any
// other encoding is unimplemented, saying which this server takes.
bool Routes::Impl::connect_compressed(const HttpRequest& request) {
    const std::string& encoding = request.content_encoding;
    if (encoding.empty() || encoding == "identity") return false;
    if (encoding == "gzip") return true;
    throw ApiError(
        ApiCode::unimplemented,
        fmt::format("Content-Encoding: got \"{}\", expected gzip or identity", encoding));
}

// Whether an Accept-Encoding lists gzip with a weight above 0.
bool Routes::Impl::takes_gzip(const std::string& accept_encoding) {
    std::size_t start = 0;
    while (start <= accept_encoding.size()) {
        const std::size_t comma =
            std::min(accept_encoding.find(',', start), accept_encoding.size());
        std::string item = accept_encoding.substr(start, comma - start);
        std::string name = item.substr(0, item.find(';'));
        name.erase(0, name.find_first_not_of(" \t"));
        name.erase(name.find_last_not_of(" \t") + 1);
        if (name == "gzip") {
            const auto q = item.find("q=");
            return q == std::string::npos || std::strtod(item.c_str() + q + 2, nullptr) > 0;
        }
        start = comma + 1;
    }
    return false;
}

}  // namespace tessera::server
