// A small HTTP/1.1 client of one keep-alive connection (Boost.Beast), for
// the `tessera` CLI and the tests: each request waits at most the timeout.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "tessera/server/http_routes.hpp"

namespace tessera::server {

class HttpClient {
public:
    // Connects; throws std::runtime_error naming the address when it cannot.
    HttpClient(const std::string& host, unsigned short port,
               std::chrono::milliseconds timeout = std::chrono::milliseconds(30000));
    ~HttpClient();
    HttpClient(const HttpClient&) = delete;
    HttpClient& operator=(const HttpClient&) = delete;

    // Every later request carries `Authorization: Bearer <token>`; an
    // empty token: none.
    void set_bearer(std::string token);

    // Sends a request on the connection and returns the response; throws
    // std::runtime_error when none comes within the timeout or the server
    // closed the connection.
    HttpResponse send(const std::string& method, const std::string& target,
                      const std::string& body = {});
    // Bytes as they are, for requests that are not HTTP.
    void send_raw(const std::string& bytes);
    // What the server answered to raw bytes, up to its closing the connection.
    std::string receive_until_closed();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// A header's value in a response (names compared without case).
std::optional<std::string> header(const HttpResponse& response, const std::string& name);

}  // namespace tessera::server
