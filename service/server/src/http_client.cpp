#include "tessera/server/http_client.hpp"

#include <fmt/format.h>
#include <strings.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

namespace tessera::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

// A frame response is one encoded image.
constexpr std::uint64_t max_response_bytes = 256u << 20;

}  // namespace

struct HttpClient::Impl {
    std::string host;
    unsigned short port;
    std::chrono::milliseconds timeout;
    std::string bearer;
    asio::io_context io;
    beast::tcp_stream stream{io};
    beast::flat_buffer buffer;

    std::string where() const { return fmt::format("http://{}:{}", host, port); }

    // Runs the asynchronous operation `start` to its end or the timeout.
    template <typename Start>
    void run(const char* what, Start start) {
        beast::error_code result;
        bool done = false;
        stream.expires_after(timeout);
        start([&](beast::error_code ec) {
            result = ec;
            done = true;
        });
        io.restart();
        io.run();
        if (!done) throw std::runtime_error(fmt::format("{}: {}: no end", where(), what));
        if (result == beast::error::timeout) {
            throw std::runtime_error(
                fmt::format("{}: {}: nothing within {} ms", where(), what, timeout.count()));
        }
        if (result)
            throw std::runtime_error(fmt::format("{}: {}: {}", where(), what, result.message()));
    }
};

HttpClient::HttpClient(const std::string& host, unsigned short port,
                       std::chrono::milliseconds timeout)
    : impl_(std::make_unique<Impl>()) {
    impl_->host = host;
    impl_->port = port;
    impl_->timeout = timeout;
    const tcp::endpoint endpoint(asio::ip::make_address(host), port);
    impl_->run("connect", [&](auto done) {
        impl_->stream.async_connect(endpoint, [done](beast::error_code ec) { done(ec); });
    });
}

HttpClient::~HttpClient() {
    beast::error_code ec;
    impl_->stream.socket().shutdown(tcp::socket::shutdown_both, ec);
}

void HttpClient::set_bearer(std::string token) { impl_->bearer = std::move(token); }

HttpResponse HttpClient::send(const std::string& method, const std::string& target,
                              const std::string& body) {
    http::request<http::string_body> request{http::string_to_verb(method), target, 11};
    if (request.method() == http::verb::unknown) request.method_string(method);
    request.set(http::field::host, fmt::format("{}:{}", impl_->host, impl_->port));
    if (!body.empty()) request.set(http::field::content_type, "application/json");
    if (!impl_->bearer.empty()) request.set(http::field::authorization, "Bearer " + impl_->bearer);
    request.body() = body;
    request.keep_alive(true);
    request.prepare_payload();
    impl_->run("request", [&](auto done) {
        http::async_write(impl_->stream, request,
                          [done](beast::error_code ec, std::size_t) { done(ec); });
    });
    http::response_parser<http::string_body> parser;
    parser.body_limit(max_response_bytes);
    impl_->run("response", [&](auto done) {
        http::async_read(impl_->stream, impl_->buffer, parser,
                         [done](beast::error_code ec, std::size_t) { done(ec); });
    });
    auto response = parser.release();
    HttpResponse out;
    out.status = static_cast<int>(response.result_int());
    out.content_type = std::string(response[http::field::content_type]);
    for (const auto& field : response) {
        out.headers.emplace_back(std::string(field.name_string()), std::string(field.value()));
    }
    out.body = std::move(response.body());
    return out;
}

void HttpClient::send_raw(const std::string& bytes) {
    impl_->run("raw request", [&](auto done) {
        asio::async_write(impl_->stream, asio::buffer(bytes),
                          [done](beast::error_code ec, std::size_t) { done(ec); });
    });
}

std::string HttpClient::receive_until_closed() {
    std::string out;
    while (true) {
        char chunk[4096];
        std::size_t got = 0;
        beast::error_code end;
        impl_->run("raw response", [&](auto done) {
            impl_->stream.async_read_some(
                asio::buffer(chunk), [&, done](beast::error_code ec, std::size_t n) {
                    got = n;
                    end = ec;
                    done(ec == asio::error::eof ? beast::error_code{} : ec);
                });
        });
        out.append(chunk, got);
        if (end == asio::error::eof) return out;
    }
}

std::optional<std::string> header(const HttpResponse& response, const std::string& name) {
    for (const auto& [key, value] : response.headers) {
        if (strcasecmp(key.c_str(), name.c_str()) == 0) return value;
    }
    return std::nullopt;
}

}  // namespace tessera::server
