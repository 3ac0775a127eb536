// One call of a tessera-server's HTTP API for the benches: `method target`
// with a bearer token, the answer's JSON body as `Out`. Throws naming the
// call and what failed; a bench has no use for a half answer.
#pragma once

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <stdexcept>
#include <string>

#include "tessera/server/http_client.hpp"

namespace tessera::bench {

// A loaded 2-core machine answers a control request within a second; 10 s
// means the server is gone or stuck.
inline constexpr std::chrono::milliseconds api_timeout{10000};

template <class Out>
Out api_call(unsigned short port, const std::string& token, const std::string& method,
             const std::string& target, const std::string& body = {}) {
    server::HttpClient client("127.0.0.1", port, api_timeout);
    client.set_bearer(token);
    const auto response = client.send(method, target, body);
    if (response.status >= 300) {
        throw std::runtime_error(
            fmt::format("{} {}: {} {}", method, target, response.status, response.body));
    }
    Out out;
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = true;
    if (!google::protobuf::util::JsonStringToMessage(response.body, &out, options).ok()) {
        throw std::runtime_error(
            fmt::format("{} {}: no {} in the answer", method, target, Out::descriptor()->name()));
    }
    return out;
}

}  // namespace tessera::bench
