#include "tessera/server/http_server.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <optional>
#include <system_error>
#include <thread>
#include <vector>

#include "stream_sinks.hpp"
#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

constexpr std::uint32_t header_limit = 16 * 1024;
// How long accepting waits after running out of descriptors.
constexpr std::chrono::milliseconds accept_backoff{100};

// The server's sockets stay its own: a process it starts (a local agent)
// must not hold its listening port or its clients' connections open.
void close_on_exec(int fd) {
    const int flags = ::fcntl(fd, F_GETFD);
    if (flags < 0 || ::fcntl(fd, F_SETFD, flags | FD_CLOEXEC) < 0) {
        throw std::system_error(errno, std::generic_category(), "http: fcntl(FD_CLOEXEC)");
    }
}
class Connection : public std::enable_shared_from_this<Connection> {
public:
    Connection(tcp::socket socket, Slot slot, const HttpServerOptions& options,
               const HttpHandler& handler, const StreamHandler& streams, ApiCounters& counters,
               asio::thread_pool& pool)
        : stream_(std::move(socket)),
          slot_(std::move(slot)),
          options_(options),
          handler_(handler),
          streams_(streams),
          counters_(counters),
          pool_(pool) {
        beast::error_code ec;
        const auto remote = stream_.socket().remote_endpoint(ec);
        if (!ec) context_.peer = fmt::format("{}:{}", remote.address().to_string(), remote.port());
    }

    void read() {
        parser_.emplace();
        parser_->body_limit(options_.body_limit);
        parser_->header_limit(header_limit);
        stream_.expires_after(options_.read_timeout);
        http::async_read(stream_, buffer_, *parser_,
                         beast::bind_front_handler(&Connection::on_read, shared_from_this()));
    }

private:
    void on_read(beast::error_code ec, std::size_t) {
        if (ec == http::error::end_of_stream || ec == beast::error::timeout ||
            ec == asio::error::connection_reset || ec == asio::error::operation_aborted) {
            close();
            return;
        }
        if (ec == http::error::body_limit) {
            answer(error(ApiError(
                       ApiCode::invalid_argument, 413,
                       fmt::format("body: over the limit of {} bytes", options_.body_limit))),
                   11, false);
            return;
        }
        if (ec == http::error::header_limit) {
            answer(error(ApiError(ApiCode::invalid_argument, 431,
                                  fmt::format("header: over the limit of {} bytes", header_limit))),
                   11, false);
            return;
        }
        if (ec) {
            // Not HTTP: told so once, then closed, as the protocol cannot
            // say where the next request would start.
            answer(error(ApiError(ApiCode::invalid_argument,
                                  fmt::format("request: not HTTP/1.1: {}", ec.message()))),
                   11, false);
            return;
        }
        auto request = parser_->release();
        const bool keep_alive = request.keep_alive();
        const unsigned version = request.version();
        HttpRequest incoming{std::string(request.method_string()),
                             std::string(request.target()),
                             request.body(),
                             std::string(request[http::field::authorization]),
                             websocket::is_upgrade(request),
                             std::string(request[http::field::content_type]),
                             std::string(request["Connect-Protocol-Version"]),
                             std::string(request["Connect-Timeout-Ms"]),
                             std::string(request[http::field::content_encoding]),
                             std::string(request[http::field::accept_encoding]),
                             std::string(request["Connect-Content-Encoding"]),
                             std::string(request["grpc-encoding"])};
        stream_.expires_never();
        // The handler may wait on the control loop: off the I/O threads.
        asio::post(pool_, [self = shared_from_this(), incoming = std::move(incoming), version,
                           keep_alive, request = std::move(request)]() mutable {
            HttpResponse response;
            std::optional<StreamAnswer> stream;
            try {
                if (self->streams_) stream = self->streams_(incoming, self->context_);
                if (!stream) response = self->handler_(incoming, self->context_);
            } catch (...) {
                response = error(to_error_response(std::current_exception()));
            }
            asio::post(self->stream_.get_executor(),
                       [self, response = std::move(response), stream = std::move(stream), version,
                        keep_alive, request = std::move(request)]() mutable {
                           if (stream) {
                               self->start_stream(std::move(*stream), std::move(request), version);
                           } else {
                               self->answer(std::move(response), version, keep_alive);
                           }
                       });
        });
    }

    // The connection becomes the stream's: this object's part ends here.
    void start_stream(StreamAnswer answer, http::request<http::string_body> request,
                      unsigned version) {
        if (answer.body) {
            counters_.count(200);
            start_body(std::move(stream_), std::move(answer.body), pool_, options_.write_timeout,
                       std::move(slot_), version, answer.content_type);
        } else if (answer.websocket) {
            counters_.count(101);
            start_websocket(std::move(stream_), std::move(answer.source), pool_, std::move(slot_),
                            std::move(request));
        } else {
            counters_.count(200);
            start_multipart(std::move(stream_), std::move(answer.source), options_.write_timeout,
                            std::move(slot_), version, answer.content_type);
        }
    }

    static HttpResponse error(const ErrorResponse& e) {
        return {e.status, "application/json", {}, e.body};
    }
    static HttpResponse error(const ApiError& e) { return error(to_error_response(e)); }

    void answer(HttpResponse response, unsigned version, bool keep_alive) {
        counters_.count(response.status);
        response_ = {};
        response_.version(version);
        response_.result(static_cast<unsigned>(response.status));
        response_.set(http::field::server, "tessera");
        response_.set(http::field::content_type, response.content_type);
        for (const auto& [name, value] : response.headers) response_.set(name, value);
        response_.body() = std::move(response.body);
        response_.keep_alive(keep_alive);
        response_.prepare_payload();
        stream_.expires_after(options_.write_timeout);
        http::async_write(
            stream_, response_,
            beast::bind_front_handler(&Connection::on_write, shared_from_this(), keep_alive));
    }

    void on_write(bool keep_alive, beast::error_code ec, std::size_t) {
        if (ec || !keep_alive) {
            close();
            return;
        }
        read();
    }

    void close() {
        beast::error_code ec;
        stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    }

    beast::tcp_stream stream_;
    Slot slot_;
    beast::flat_buffer buffer_;
    std::optional<http::request_parser<http::string_body>> parser_;
    http::response<http::string_body> response_;
    const HttpServerOptions& options_;
    const HttpHandler& handler_;
    const StreamHandler& streams_;
    ApiCounters& counters_;
    asio::thread_pool& pool_;
    RequestContext context_;
};

}  // namespace

struct HttpServer::Impl {
    HttpServerOptions options;
    HttpHandler handler;
    StreamHandler streams;
    ApiCounters& counters;
    asio::io_context io;
    tcp::acceptor acceptor{io};
    asio::steady_timer retry{io};
    bool backing_off = false;  // touched by the accept handler alone
    std::atomic<int> open{0};  // connections and streams open now
    const std::shared_ptr<const std::string> refusal = refusal_of(options.max_connections);
    asio::thread_pool pool;
    std::vector<std::thread> threads;

    Impl(HttpServerOptions o, HttpHandler h, ApiCounters& c, StreamHandler s)
        : options(std::move(o)),
          handler(std::move(h)),
          streams(std::move(s)),
          counters(c),
          io(options.io_threads),
          pool(static_cast<std::size_t>(options.handler_threads)) {
        const std::string where = fmt::format("{}:{}", options.host, options.port);
        try {
            const auto address = asio::ip::make_address(options.host);
            const tcp::endpoint endpoint(address, options.port);
            acceptor.open(endpoint.protocol());
            close_on_exec(acceptor.native_handle());
            acceptor.set_option(asio::socket_base::reuse_address(true));
            acceptor.bind(endpoint);
            acceptor.listen(asio::socket_base::max_listen_connections);
        } catch (const std::exception& e) {
            throw std::runtime_error(fmt::format("http: cannot listen on {}: {}", where, e.what()));
        }
        accept();
        for (int i = 0; i < options.io_threads; ++i) threads.emplace_back([this] { io.run(); });
    }

    void accept() {
        acceptor.async_accept(
            asio::make_strand(io), [this](beast::error_code ec, tcp::socket socket) {
                if (ec == asio::error::operation_aborted) return;
                if (ec == asio::error::no_descriptors || ec == asio::error::no_buffer_space ||
                    ec == asio::error::no_memory) {
                    // Out of descriptors or memory: accepting again at once
                    // would fail again at once, spinning a core. The kernel
                    // holds the waiting connections in the listen backlog.
                    if (std::exchange(backing_off, true) == false) {
                        spdlog::warn("http: accept: {}; accepting again every {} ms until it works",
                                     ec.message(), accept_backoff.count());
                    }
                    retry.expires_after(accept_backoff);
                    retry.async_wait([this](beast::error_code wait) {
                        if (wait != asio::error::operation_aborted) accept();
                    });
                    return;
                }
                if (ec) {
                    spdlog::warn("http: accept: {}", ec.message());
                } else {
                    if (std::exchange(backing_off, false)) spdlog::info("http: accepting again");
                    close_on_exec(socket.native_handle());
                    if (auto slot = take_slot()) {
                        std::make_shared<Connection>(std::move(socket), std::move(slot), options,
                                                     handler, streams, counters, pool)
                            ->read();
                    } else {
                        refuse(std::move(socket));
                    }
                }
                accept();
            });
    }

    // A slot of max_connections, or nothing when all are taken.
    Slot take_slot() {
        if (open.fetch_add(1) >= options.max_connections) {
            open.fetch_sub(1);
            return nullptr;
        }
        // Its pointer is the server's, only so that the slot tests true.
        return Slot(static_cast<void*>(this), [this](void*) { open.fetch_sub(1); });
    }

    // Past max_connections: told so in one write and closed, without
    // reading the request, so that a flood costs no handler thread.
    void refuse(tcp::socket socket) {
        counters.count(503);
        auto held = std::make_shared<tcp::socket>(std::move(socket));
        asio::async_write(*held, asio::buffer(*refusal),
                          [held, response = refusal](beast::error_code, std::size_t) {
                              beast::error_code ignored;
                              held->shutdown(tcp::socket::shutdown_both, ignored);
                          });
    }

    // The whole answer past max_connections, the API's error body in it:
    // the same for every connection refused.
    static std::shared_ptr<const std::string> refusal_of(int max_connections) {
        const auto error = to_error_response(
            ApiError(ApiCode::unavailable,
                     fmt::format("the server has {} connections open, its most; try again",
                                 max_connections)));
        return std::make_shared<const std::string>(
            fmt::format("HTTP/1.1 503 Service Unavailable\r\nServer: tessera\r\nRetry-After: 1\r\n"
                        "Content-Type: application/json\r\nConnection: close\r\nContent-Length: {}"
                        "\r\n\r\n{}",
                        error.body.size(), error.body));
    }

    ~Impl() {
        io.stop();
        for (auto& t : threads) t.join();
        pool.join();
    }
};

HttpServer::HttpServer(HttpServerOptions options, HttpHandler handler, ApiCounters& counters,
                       StreamHandler streams)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(handler), counters,
                                   std::move(streams))) {}

HttpServer::~HttpServer() = default;

unsigned short HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

std::string HttpServer::url() const {
    const std::string& host = impl_->options.host;
    // An IPv6 address goes in brackets in a URL.
    const bool v6 = host.find(':') != std::string::npos;
    return fmt::format("http://{}{}{}:{}", v6 ? "[" : "", host, v6 ? "]" : "", port());
}

std::pair<std::string, unsigned short> parse_listen(const std::string& text) {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
        throw std::invalid_argument("--listen \"" + text + "\": expected HOST:PORT");
    }
    std::string host = text.substr(0, colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
        host = host.substr(1, host.size() - 2);
    }
    const std::string port = text.substr(colon + 1);
    if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 ||
        std::stoul(port) > 65535) {
        throw std::invalid_argument("--listen \"" + text + "\": port \"" + port +
                                    "\", expected 0 to 65535");
    }
    return {host, static_cast<unsigned short>(std::stoul(port))};
}

}  // namespace tessera::server
