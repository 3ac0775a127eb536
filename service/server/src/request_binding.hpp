// How an HTTP request becomes a call of the API: its target split into the
// path and the query (percent-decoded), a route's path matched with its
// parameters, the request message filled from the JSON body, the path and
// the query (unknown fields refused with the field named), the response
// message printed as JSON, and the bearer token of the Authorization
// header. Private to the server library.
#pragma once

#include <google/protobuf/message.h>

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tessera/server/caller.hpp"

namespace tessera::server {

struct Target {
    std::string path;
    std::vector<std::pair<std::string, std::string>> query;
};

Target parse_target(const std::string& target);

// The path's parameters when it matches `pattern`.
std::optional<std::map<std::string, std::string>> match(const std::string& pattern,
                                                        const std::string& path);

// The request message of a call: the JSON body, then the path's and the
// query's parameters, each a field of the message.
void fill_request(google::protobuf::Message& request, const std::string& body,
                  const std::map<std::string, std::string>& params,
                  const std::vector<std::pair<std::string, std::string>>& query);

std::string to_json(const google::protobuf::Message& message);

// Who asks: the bearer token as it came, for the control loop, and who the
// key table judged it to be before anything of the request was parsed.
struct Bearer {
    std::string credential;
    Caller caller;
    // The caller's own bound on the answer (Connect-Timeout-Ms, a gRPC
    // deadline), where shorter than the server's.
    std::optional<std::chrono::milliseconds> deadline;
};

// The bearer token of an Authorization header.
std::string bearer_token(const std::string& authorization);

}  // namespace tessera::server
