#include "stream_sinks.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <future>
#include <optional>

namespace tessera::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

// Camera events and quality requests are small; anything far larger is
// not one.
constexpr std::size_t websocket_message_limit = 64 * 1024;

// Text messages (a frame's statistics, answers to the client) a stream
// may have waiting while a slow client reads; one more and it is closed.
constexpr std::size_t max_waiting_texts = 64;

// The head of a response whose body goes on until the connection closes.
std::string streamed_header(unsigned version, const std::string& content_type) {
    return fmt::format(
        "HTTP/{}.{} 200 OK\r\nServer: tessera\r\nContent-Type: {}\r\n"
        "Cache-Control: no-store\r\nConnection: close\r\n\r\n",
        version / 10, version % 10, content_type);
}

// Writes the head of a streamed response into `stream` from `header`, its
// owner's, which must outlive the write; then `written(ok)`.
template <class Written>
void send_streamed_header(beast::tcp_stream& stream, std::string& header, unsigned version,
                          const std::string& content_type, std::chrono::milliseconds timeout,
                          Written written) {
    header = streamed_header(version, content_type);
    stream.expires_after(timeout);
    asio::async_write(stream, asio::buffer(header),
                      [written = std::move(written)](beast::error_code ec, std::size_t) mutable {
                          written(!ec);
                      });
}

// Reads from `stream` into `byte` until the client leaves, then `left()`:
// a streamed response's client sends nothing after its request, so EOF or
// an error is its leaving. `left` holds the owner of `stream` and `byte`.
template <class Left>
void watch_leaving(beast::tcp_stream& stream, char& byte, Left left) {
    stream.socket().async_read_some(
        asio::buffer(&byte, 1),
        [&stream, &byte, left = std::move(left)](beast::error_code ec, std::size_t) mutable {
            if (ec) {
                left();
                return;
            }
            watch_leaving(stream, byte, std::move(left));
        });
}

// What a stream sink shares whichever its transport: the newest frame
// waits while one is written (an older one is dropped), text messages
// queue, up to max_waiting_texts.
class Outbox {
public:
    // False when the message would be a text beyond the bound.
    bool put(std::shared_ptr<const std::string> message, bool text) {
        if (text) {
            if (texts_.size() >= max_waiting_texts) return false;
            texts_.push_back(std::move(message));
        } else {
            frame_ = std::move(message);
        }
        return true;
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
// handler), drained() (the outbox is empty and the stream is closing),
// overflowed() (the client fell too far behind) and finish() (it ends,
// setting finished_).
template <class Sink>
class OutboxSink : public StreamSink, public std::enable_shared_from_this<Sink> {
public:
    void offer(std::shared_ptr<const std::string> message, bool text) override {
        asio::post(sink().executor(), [self = self(), message, text]() mutable {
            if (self->finished_ || self->closing_) return;
            if (!self->outbox_.put(std::move(message), text)) {
                spdlog::warn("http: a stream's client fell {} messages behind; closed",
                             max_waiting_texts);
                self->sink().overflowed();
                return;
            }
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
                  asio::thread_pool& pool, Slot slot)
        : ws_(std::move(stream)), source_(std::move(source)), pool_(pool), slot_(std::move(slot)) {}

    void start(http::request<http::string_body> request) {
        // A frame goes out as soon as it is written, and a client's ack is
        // answered by the next at once: no wait for the segments before it.
        beast::error_code ignored;
        beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ignored);
        ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
        // A frame goes out as one message frame, written from the shared
        // bytes in as few system calls as the socket takes: Beast's default
        // cuts every message into 4 KiB fragments, a write each, which for
        // many viewers of large frames costs more than the rendering.
        ws_.auto_fragment(false);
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
            // One message at a time: the next is read once this one is
            // handled, so a client that floods waits on TCP, not in memory.
            asio::post(self->pool_, [self, source = self->source_, text = std::move(text)] {
                if (source) source->receive(text);
                asio::post(self->ws_.get_executor(), [self] {
                    if (!self->finished_) self->read();
                });
            });
        });
    }

    void overflowed() {
        closing_ = true;
        close_code_ = websocket::close_code::policy_error;
        close_reason_ = "too far behind: more than 64 messages waiting";
        if (!writing_) close();
    }

    auto executor() { return ws_.get_executor(); }

    template <class Handler>
    void write(const std::string& message, bool text, Handler handler) {
        ws_.text(text);
        ws_.async_write(asio::buffer(message), std::move(handler));
    }

    void drained() { close(); }

    void close() {
        ws_.async_close(websocket::close_reason(close_code_, close_reason_),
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
    Slot slot_;
    beast::flat_buffer in_;
    websocket::close_code close_code_ = websocket::close_code::normal;
    std::string close_reason_;
};

// A multipart/x-mixed-replace response: the header, then each part as it
// comes, until either side ends it.
class MultipartSink : public OutboxSink<MultipartSink> {
    friend class OutboxSink<MultipartSink>;

public:
    MultipartSink(beast::tcp_stream stream, std::shared_ptr<StreamSource> source,
                  std::chrono::milliseconds write_timeout, Slot slot)
        : stream_(std::move(stream)),
          source_(std::move(source)),
          write_timeout_(write_timeout),
          slot_(std::move(slot)) {}

    void start(unsigned version, const std::string& content_type) {
        send_streamed_header(stream_, header_, version, content_type, write_timeout_,
                             [self = shared_from_this()](bool written) {
                                 if (!written) {
                                     self->finish();
                                     return;
                                 }
                                 self->source_->start(self);
                                 watch_leaving(self->stream_, self->sink_byte_,
                                               [self] { self->finish(); });
                             });
    }

    void end(const std::string&) override {
        asio::post(stream_.get_executor(), [self = shared_from_this()] {
            self->closing_ = true;
            if (!self->writing_) self->finish();
        });
    }

private:
    auto executor() { return stream_.get_executor(); }

    template <class Handler>
    void write(const std::string& message, bool, Handler handler) {
        stream_.expires_after(write_timeout_);
        asio::async_write(stream_, asio::buffer(message), std::move(handler));
    }

    void drained() { finish(); }

    void overflowed() { finish(); }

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
    Slot slot_;
    std::string header_;
    char sink_byte_ = 0;
};

// A response body written as it goes by a function on a pool thread: each
// write posted to the connection's strand and waited for, so the writer
// goes no faster than the client reads; the client's leaving (EOF on the
// read side, a failed write) is what `gone` says.
class BodyStream : public std::enable_shared_from_this<BodyStream> {
public:
    BodyStream(beast::tcp_stream stream, std::function<void(const StreamCall&)> body,
               asio::thread_pool& pool, std::chrono::milliseconds write_timeout, Slot slot)
        : stream_(std::move(stream)),
          body_(std::move(body)),
          pool_(pool),
          write_timeout_(write_timeout),
          slot_(std::move(slot)) {}

    void start(unsigned version, const std::string& content_type) {
        send_streamed_header(stream_, header_, version, content_type, write_timeout_,
                             [self = shared_from_this()](bool written) {
                                 if (!written) {
                                     self->finish();
                                     return;
                                 }
                                 watch_leaving(self->stream_, self->sink_byte_,
                                               [self] { self->gone_ = true; });
                                 asio::post(self->pool_, [self] { self->run(); });
                             });
    }

private:
    void run() {
        const StreamCall call{[this](const std::string& bytes) { return write(bytes); },
                              [this] { return gone_.load(); }};
        try {
            body_(call);
        } catch (const std::exception& e) {
            spdlog::warn("http: a response body ended: {}", e.what());
        }
        asio::post(stream_.get_executor(), [self = shared_from_this()] { self->finish(); });
    }

    // On the pool thread: the bytes written, or false once the client is
    // gone. The write's state is shared with its handlers, which a server
    // that stops may drop uncalled: the wait ends at the write's timeout.
    bool write(const std::string& bytes) {
        if (gone_) return false;
        struct Write {
            std::string bytes;
            std::promise<bool> written;
        };
        auto state = std::make_shared<Write>(Write{bytes, {}});
        auto written = state->written.get_future();
        asio::post(stream_.get_executor(), [self = shared_from_this(), state] {
            self->stream_.expires_after(self->write_timeout_);
            asio::async_write(self->stream_, asio::buffer(state->bytes),
                              [self, state](beast::error_code ec, std::size_t) {
                                  if (ec) self->gone_ = true;
                                  state->written.set_value(!ec);
                              });
        });
        // The write's own timer ends it first; this is for a stopped server.
        if (written.wait_for(write_timeout_ + std::chrono::seconds(1)) !=
            std::future_status::ready) {
            gone_ = true;
            return false;
        }
        return written.get();
    }

    void finish() {
        gone_ = true;
        beast::error_code ec;
        stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
    }

    beast::tcp_stream stream_;
    std::function<void(const StreamCall&)> body_;
    asio::thread_pool& pool_;
    std::chrono::milliseconds write_timeout_;
    Slot slot_;
    std::string header_;
    std::atomic<bool> gone_{false};
    char sink_byte_ = 0;
};

}  // namespace

void start_body(beast::tcp_stream stream, std::function<void(const StreamCall&)> body,
                asio::thread_pool& pool, std::chrono::milliseconds write_timeout, Slot slot,
                unsigned version, const std::string& content_type) {
    std::make_shared<BodyStream>(std::move(stream), std::move(body), pool, write_timeout,
                                 std::move(slot))
        ->start(version, content_type);
}

void start_websocket(beast::tcp_stream stream, std::shared_ptr<StreamSource> source,
                     asio::thread_pool& pool, Slot slot, http::request<http::string_body> request) {
    std::make_shared<WebSocketSink>(std::move(stream), std::move(source), pool, std::move(slot))
        ->start(std::move(request));
}

void start_multipart(beast::tcp_stream stream, std::shared_ptr<StreamSource> source,
                     std::chrono::milliseconds write_timeout, Slot slot, unsigned version,
                     const std::string& content_type) {
    std::make_shared<MultipartSink>(std::move(stream), std::move(source), write_timeout,
                                    std::move(slot))
        ->start(version, content_type);
}

}  // namespace tessera::server
