#include "tessera/server/http_server.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <optional>
#include <thread>
#include <vector>

#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

constexpr std::uint32_t header_limit = 16 * 1024;
// Camera events and quality requests are small; anything far larger is
// not one.
constexpr std::size_t websocket_message_limit = 64 * 1024;

// What a stream sink shares whichever its transport: the newest frame
// waits while one is written, text messages queue.
class Outbox {
public:
    void put(std::shared_ptr<const std::string> message, bool text) {
        if (text) {
            texts_.push_back(std::move(message));
        } else {
            frame_ = std::move(message);
        }
    }
    // The next message and whether it is text; nothing when none waits.
    std::optional<std::pair<std::shared_ptr<const std::string>, bool>> take() {
        if (!texts_.empty()) {
            auto text = std::move(texts_.front());
            texts_.pop_front();
            return std::pair{std::move(text), true};
        }
        if (frame_) return std::pair{std::exchange(frame_, nullptr), false};
        return std::nullopt;
    }

private:
    std::deque<std::shared_ptr<const std::string>> texts_;
    std::shared_ptr<const std::string> frame_;
};

// A sink that writes its outbox one message at a time on its stream's
// strand. `Sink` gives the transport: executor(), write(message, text,
// handler), drained() (the outbox is empty and the stream is closing) and
// finish() (it ends, setting finished_).
template <class Sink>
class OutboxSink : public StreamSink, public std::enable_shared_from_this<Sink> {
public:
    void offer(std::shared_ptr<const std::string> message, bool text) override {
        asio::post(sink().executor(), [self = self(), message, text]() mutable {
            if (self->finished_ || self->closing_) return;
            self->outbox_.put(std::move(message), text);
            if (!self->writing_) self->write_next();
        });
    }

protected:
    std::shared_ptr<Sink> self() { return this->shared_from_this(); }
    Sink& sink() { return static_cast<Sink&>(*this); }

    void write_next() {
        auto next = outbox_.take();
        if (!next) {
            writing_ = false;
            if (closing_) sink().drained();
            return;
        }
        writing_ = true;
        current_ = std::move(next->first);
        sink().write(*current_, next->second, [self = self()](beast::error_code ec, std::size_t) {
            self->current_.reset();
            if (ec) {
                self->finish();
                return;
            }
            self->write_next();
        });
    }

    Outbox outbox_;
    // The message being written, alive until its write completes.
    std::shared_ptr<const std::string> current_;
    bool writing_ = false;
    bool closing_ = false;
    bool finished_ = false;
};

// A WebSocket: frames out as binary messages, the client's text messages
// in to the source (on a handler thread, as they may call the control
// loop). Everything on the stream happens on its strand.
class WebSocketSink : public OutboxSink<WebSocketSink> {
    friend class OutboxSink<WebSocketSink>;

public:
    WebSocketSink(beast::tcp_stream stream, std::shared_ptr<StreamSource> source,
                  asio::thread_pool& pool)
        : ws_(std::move(stream)), source_(std::move(source)), pool_(pool) {}

    void start(http::request<http::string_body> request) {
        // A frame goes out as soon as it is written, and a client's ack is
        // answered by the next at once: no wait for the segments before it.
        beast::error_code ignored;
        beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ignored);
        ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
        ws_.read_message_max(websocket_message_limit);
        ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
            if (ec) {
                self->finish();
                return;
            }
            self->source_->start(self);
            self->read();
        });
    }

    void end(const std::string& reason) override {
        asio::post(ws_.get_executor(), [self = shared_from_this(), reason] {
            if (self->finished_ || self->closing_) return;
            self->closing_ = true;
            // A close frame's reason holds at most 123 bytes.
            self->close_reason_ = reason.substr(0, 123);
            if (!self->writing_) self->close();
        });
    }

private:
    void read() {
        ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
            if (ec) {
                self->finish();
                return;
            }
            std::string text = beast::buffers_to_string(self->in_.data());
            self->in_.consume(self->in_.size());
            asio::post(self->pool_, [source = self->source_, text = std::move(text)] {
                if (source) source->receive(text);
            });
            self->read();
        });
    }

    auto executor() { return ws_.get_executor(); }

    template <class Handler>
    void write(const std::string& message, bool text, Handler handler) {
        ws_.text(text);
        ws_.async_write(asio::buffer(message), std::move(handler));
    }

    void drained() { close(); }

    void close() {
        ws_.async_close(websocket::close_reason(websocket::close_code::normal, close_reason_),
                        [self = shared_from_this()](beast::error_code) { self->finish(); });
    }

    void finish() {
        if (finished_) return;
        finished_ = true;
        if (source_) source_->stop();
        source_.reset();
    }

    websocket::stream<beast::tcp_stream> ws_;
    std::shared_ptr<StreamSource> source_;
    asio::thread_pool& pool_;
    beast::flat_buffer in_;
    std::string close_reason_;
};

// A multipart/x-mixed-replace response: the header, then each part as it
// comes, until either side ends it.
class MultipartSink : public OutboxSink<MultipartSink> {
    friend class OutboxSink<MultipartSink>;

public:
    MultipartSink(beast::tcp_stream stream, std::shared_ptr<StreamSource> source,
                  std::chrono::milliseconds write_timeout)
        : stream_(std::move(stream)), source_(std::move(source)), write_timeout_(write_timeout) {}

    void start(unsigned version, const std::string& content_type) {
        header_ = fmt::format(
            "HTTP/{}.{} 200 OK\r\nServer: tessera\r\nContent-Type: {}\r\n"
            "Cache-Control: no-store\r\nConnection: close\r\n\r\n",
            version / 10, version % 10, content_type);
        stream_.expires_after(write_timeout_);
        asio::async_write(stream_, asio::buffer(header_),
                          [self = shared_from_this()](beast::error_code ec, std::size_t) {
                              if (ec) {
                                  self->finish();
                                  return;
                              }
                              self->source_->start(self);
                              // Reading nothing but the client's leaving.
                              self->watch_close();
                          });
    }

    void end(const std::string&) override {
        asio::post(stream_.get_executor(), [self = shared_from_this()] {
            self->closing_ = true;
            if (!self->writing_) self->finish();
        });
    }

private:
    void watch_close() {
        stream_.socket().async_read_some(
            asio::buffer(sink_byte_),
            [self = shared_from_this()](beast::error_code ec, std::size_t) {
                // A client of a multipart stream sends nothing more; EOF or
                // an error means it left.
                if (ec) {
                    self->finish();
                } else {
                    self->watch_close();
                }
            });
    }

    auto executor() { return stream_.get_executor(); }

    template <class Handler>
    void write(const std::string& message, bool, Handler handler) {
        stream_.expires_after(write_timeout_);
        asio::async_write(stream_, asio::buffer(message), std::move(handler));
    }

    void drained() { finish(); }

    void finish() {
        if (finished_) return;
        finished_ = true;
        beast::error_code ec;
        stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
        if (source_) source_->stop();
        source_.reset();
    }

    beast::tcp_stream stream_;
    std::shared_ptr<StreamSource> source_;
    std::chrono::milliseconds write_timeout_;
    std::string header_;
    char sink_byte_[1]{};
};

class Connection : public std::enable_shared_from_this<Connection> {
public:
    Connection(tcp::socket socket, const HttpServerOptions& options, const HttpHandler& handler,
               const StreamHandler& streams, HttpCounters& counters, asio::thread_pool& pool)
        : stream_(std::move(socket)),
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
        HttpRequest incoming{std::string(request.method_string()), std::string(request.target()),
                             request.body(), std::string(request[http::field::authorization]),
                             websocket::is_upgrade(request)};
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
        if (answer.websocket) {
            counters_.count(101);
            std::make_shared<WebSocketSink>(std::move(stream_), std::move(answer.source), pool_)
                ->start(std::move(request));
        } else {
            counters_.count(200);
            std::make_shared<MultipartSink>(std::move(stream_), std::move(answer.source),
                                            options_.write_timeout)
                ->start(version, answer.content_type);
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
    beast::flat_buffer buffer_;
    std::optional<http::request_parser<http::string_body>> parser_;
    http::response<http::string_body> response_;
    const HttpServerOptions& options_;
    const HttpHandler& handler_;
    const StreamHandler& streams_;
    HttpCounters& counters_;
    asio::thread_pool& pool_;
    RequestContext context_;
};

}  // namespace

struct HttpServer::Impl {
    HttpServerOptions options;
    HttpHandler handler;
    StreamHandler streams;
    HttpCounters& counters;
    asio::io_context io;
    tcp::acceptor acceptor{io};
    asio::thread_pool pool;
    std::vector<std::thread> threads;

    Impl(HttpServerOptions o, HttpHandler h, HttpCounters& c, StreamHandler s)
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
        acceptor.async_accept(asio::make_strand(io),
                              [this](beast::error_code ec, tcp::socket socket) {
                                  if (ec == asio::error::operation_aborted) return;
                                  if (ec) {
                                      spdlog::warn("http: accept: {}", ec.message());
                                  } else {
                                      std::make_shared<Connection>(std::move(socket), options,
                                                                   handler, streams, counters, pool)
                                          ->read();
                                  }
                                  accept();
                              });
    }

    ~Impl() {
        io.stop();
        for (auto& t : threads) t.join();
        pool.join();
    }
};

HttpServer::HttpServer(HttpServerOptions options, HttpHandler handler, HttpCounters& counters,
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
