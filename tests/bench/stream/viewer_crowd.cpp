#include "viewer_crowd.hpp"

#include <fmt/format.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace tessera::bench {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

// A continuous session sends a frame many times a second; this long
// without one is a stalled stream.
constexpr int read_timeout_s = 10;

}  // namespace

ViewerCrowd::ViewerCrowd(unsigned short port, std::string target, int viewers,
                         std::chrono::milliseconds drawing)
    : port_(port), target_(std::move(target)), drawing_(drawing) {
    for (int i = 0; i < viewers; ++i) {
        auto viewer = std::make_unique<Viewer>();
        viewer->thread = std::thread([this, v = viewer.get()] { watch(*v); });
        viewers_.push_back(std::move(viewer));
    }
}

ViewerCrowd::~ViewerCrowd() {
    stopping_ = true;
    for (auto& viewer : viewers_) viewer->thread.join();
}

void ViewerCrowd::watch(Viewer& viewer) {
    try {
        asio::io_context io;
        websocket::stream<beast::tcp_stream> ws(io);
        auto& layer = beast::get_lowest_layer(ws);
        layer.socket().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port_));
        // An ack goes out at once, as a browser sends its messages.
        layer.socket().set_option(tcp::no_delay(true));
        // Blocking reads know no Beast deadline: the socket's own.
        const timeval limit{read_timeout_s, 0};
        ::setsockopt(layer.socket().native_handle(), SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof limit);
        ws.handshake(fmt::format("127.0.0.1:{}", port_), target_);
        beast::flat_buffer buffer;
        while (!stopping_) {
            buffer.clear();
            ws.read(buffer);
            if (ws.got_text()) continue;  // an error message for the client
            const auto* bytes = static_cast<const unsigned char*>(buffer.data().data());
            const std::size_t size = buffer.size();
            if (size < 4) throw std::runtime_error(fmt::format("a frame of {} bytes", size));
            const std::size_t n = std::size_t(bytes[0]) << 24 | std::size_t(bytes[1]) << 16 |
                                  std::size_t(bytes[2]) << 8 | std::size_t(bytes[3]);
            if (4 + n > size) {
                throw std::runtime_error(
                    fmt::format("a frame header of {} bytes in {} bytes", n, size));
            }
            const auto header = nlohmann::json::parse(bytes + 4, bytes + 4 + n);
            if (drawing_.count() > 0) std::this_thread::sleep_for(drawing_);
            ws.text(true);
            ws.write(asio::buffer(nlohmann::json{{"ack", header.at("frame")}}.dump()));
            viewer.bytes += size;
            ++viewer.frames;
        }
        beast::error_code ignored;
        ws.close(websocket::close_code::normal, ignored);
    } catch (const std::exception& e) {
        viewer.error = e.what();
        viewer.failed = true;
    }
}

std::vector<std::uint64_t> ViewerCrowd::frames() const {
    std::vector<std::uint64_t> out;
    for (const auto& viewer : viewers_) out.push_back(viewer->frames);
    return out;
}

std::uint64_t ViewerCrowd::bytes() const {
    std::uint64_t total = 0;
    for (const auto& viewer : viewers_) total += viewer->bytes;
    return total;
}

std::vector<std::string> ViewerCrowd::errors() const {
    std::vector<std::string> out;
    for (std::size_t i = 0; i < viewers_.size(); ++i) {
        if (viewers_[i]->failed) out.push_back(fmt::format("viewer {}: {}", i, viewers_[i]->error));
    }
    return out;
}

void ViewerCrowd::wait_for_frames(std::chrono::milliseconds timeout) const {
    const auto deadline = Clock::now() + timeout;
    while (true) {
        std::string missing;
        int without = 0;
        for (std::size_t i = 0; i < viewers_.size(); ++i) {
            const auto& viewer = *viewers_[i];
            if (viewer.frames > 0) continue;
            ++without;
            if (viewer.failed) missing += fmt::format("; viewer {}: {}", i, viewer.error);
        }
        if (without == 0) return;
        if (Clock::now() >= deadline) {
            throw std::runtime_error(fmt::format("{} of {} viewers without a frame after {} ms{}",
                                                 without, viewers_.size(), timeout.count(),
                                                 missing));
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

}  // namespace tessera::bench
