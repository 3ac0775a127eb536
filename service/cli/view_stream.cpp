#include "view_stream.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

namespace tessera::cli {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

// A still PNG of a large window is tens of megabytes; Beast's default of
// 16 MB would refuse a 4K one.
constexpr std::size_t message_limit = std::size_t(512) << 20;
// How long a close handshake may take before the connection is dropped.
constexpr std::chrono::seconds close_timeout{5};

// The API's error body {"code","message"} as "code: message", else the
// body as it came.
std::string api_error(const std::string& body) {
    try {
        const auto error = nlohmann::json::parse(body);
        return error.at("code").get<std::string>() + ": " + error.at("message").get<std::string>();
    } catch (const std::exception&) {
        return body;
    }
}

}  // namespace

struct ViewStream::Impl {
    SessionUrl url;
    asio::io_context io;
    websocket::stream<beast::tcp_stream> ws{io};
    beast::flat_buffer in;
    std::thread thread;

    // The network thread's own.
    std::deque<std::string> outbox;
    bool writing = false;
    bool closing = false;
    bool finished = false;

    // Handed over to the window's thread.
    mutable std::mutex mutex;
    std::optional<ViewFrame> frame;
    std::optional<StreamEnd> end;
    std::function<void()> wake;

    void read() {
        ws.async_read(in, [this](beast::error_code ec, std::size_t) {
            if (ec) {
                finish(ec);
                return;
            }
            const std::string bytes = beast::buffers_to_string(in.data());
            in.consume(in.size());
            if (ws.got_text()) {
                // Answers to messages the server did not take; the stream
                // goes on.
                spdlog::warn("{}: the server says: {}", url.session, bytes);
            } else {
                receive(bytes);
            }
            read();
        });
    }

    void receive(const std::string& bytes) {
        ViewFrame next;
        try {
            const FrameMessage message = parse_frame_message(bytes);
            next.header = message.header;
            next.image = decode_image(message.header.format, message.image);
            if (next.image.width != next.header.width || next.image.height != next.header.height) {
                throw std::runtime_error(
                    "frame " + std::to_string(next.header.frame) + ": the header says " +
                    std::to_string(next.header.width) + "x" + std::to_string(next.header.height) +
                    ", the " + std::string(format_name(next.header.format)) + " file is " +
                    std::to_string(next.image.width) + "x" + std::to_string(next.image.height));
            }
        } catch (const std::exception& e) {
            spdlog::warn("{}: a frame dropped: {}", url.session, e.what());
            return;
        }
        {
            std::lock_guard lock(mutex);
            frame = std::move(next);
        }
        wake();
    }

    void write_next() {
        if (outbox.empty()) {
            writing = false;
            if (closing) close();
            return;
        }
        writing = true;
        ws.text(true);
        ws.async_write(asio::buffer(outbox.front()), [this](beast::error_code ec, std::size_t) {
            outbox.pop_front();
            if (ec) {
                // The read sees the same broken connection and says why.
                writing = false;
                return;
            }
            write_next();
        });
    }

    void close() {
        ws.async_close(websocket::close_code::normal, [](beast::error_code) {});
    }

    void finish(beast::error_code ec) {
        finished = true;
        StreamEnd why;
        if (ec == websocket::error::closed) {
            const auto& reason = ws.reason();
            why.closed = true;
            why.reason = reason.reason.empty() ? "the server closed the stream (code " +
                                                     std::to_string(reason.code) + ")"
                                               : std::string(reason.reason.c_str());
        } else {
            why.reason = "the stream broke: " + ec.message();
        }
        {
            std::lock_guard lock(mutex);
            end = std::move(why);
        }
        wake();
    }
};

ViewStream::ViewStream(const SessionUrl& url, const std::string& api_key,
                       std::chrono::milliseconds timeout)
    : impl_(std::make_unique<Impl>()) {
    impl_->url = url;
    const std::string where = url.origin() + "/v1/sessions/" + url.session;
    auto& ws = impl_->ws;
    auto& layer = beast::get_lowest_layer(ws);
    ws.set_option(websocket::stream_base::decorator([api_key](websocket::request_type& request) {
        request.set(http::field::authorization, "Bearer " + api_key);
        request.set(http::field::user_agent, "tessera-view");
    }));
    ws.read_message_max(message_limit);

    // Connect and handshake asynchronously, as only asynchronous operations
    // keep the stream's deadline.
    beast::error_code resolve_error, connect_error, handshake_error;
    websocket::response_type response;
    tcp::resolver resolver(impl_->io);
    layer.expires_after(timeout);
    resolver.async_resolve(
        url.host, std::to_string(url.port),
        [&](beast::error_code ec, tcp::resolver::results_type results) {
            resolve_error = ec;
            if (ec) return;
            layer.async_connect(results, [&](beast::error_code ec2, const tcp::endpoint&) {
                connect_error = ec2;
                if (ec2) return;
                // Acks are a few bytes each: sent at once, not held back
                // until the frame before them is acknowledged by TCP.
                layer.socket().set_option(tcp::no_delay(true));
                ws.async_handshake(
                    response, url.origin().substr(std::string_view("http://").size()),
                    url.websocket_target(), [&](beast::error_code ec3) { handshake_error = ec3; });
            });
        });
    impl_->io.run();
    impl_->io.restart();
    if (resolve_error) {
        throw std::runtime_error("view: cannot resolve " + url.host + ": " +
                                 resolve_error.message());
    }
    if (connect_error) {
        throw std::runtime_error("view: cannot connect to " + url.origin() + ": " +
                                 connect_error.message());
    }
    if (handshake_error) {
        const unsigned status = response.result_int();
        if (status == 0) {
            throw std::runtime_error("view: " + where +
                                     ": no WebSocket: " + handshake_error.message());
        }
        std::string what = "view: " + where + " answered " + std::to_string(status);
        const std::string body = api_error(response.body());
        if (!body.empty()) what += " " + body;
        if (status == 401) what += " (the API key was refused: --api-key or $TESSERA_API_KEY)";
        if (status == 404) what += " (no such session, or not this key's)";
        throw std::runtime_error(what);
    }
    // From here the WebSocket's own timeouts: none while idle, as a session
    // at rest sends nothing, and a bounded close.
    layer.expires_never();
    websocket::stream_base::timeout limits{};
    limits.handshake_timeout = close_timeout;
    limits.idle_timeout = websocket::stream_base::none();
    limits.keep_alive_pings = false;
    ws.set_option(limits);
}

ViewStream::~ViewStream() {
    if (impl_->thread.joinable()) {
        asio::post(impl_->io, [impl = impl_.get()] {
            if (impl->finished || impl->closing) return;
            impl->closing = true;
            if (!impl->writing) impl->close();
        });
        impl_->thread.join();
    }
}

void ViewStream::start(std::function<void()> wake) {
    impl_->wake = std::move(wake);
    impl_->read();
    impl_->thread = std::thread([impl = impl_.get()] { impl->io.run(); });
}

void ViewStream::send(std::string text) {
    asio::post(impl_->io, [impl = impl_.get(), text = std::move(text)]() mutable {
        if (impl->finished || impl->closing) return;
        impl->outbox.push_back(std::move(text));
        if (!impl->writing) impl->write_next();
    });
}

std::optional<ViewFrame> ViewStream::take_frame() {
    std::lock_guard lock(impl_->mutex);
    std::optional<ViewFrame> out = std::move(impl_->frame);
    impl_->frame.reset();
    return out;
}

std::optional<StreamEnd> ViewStream::end() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->end;
}

}  // namespace tessera::cli
