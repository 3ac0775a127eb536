#include "ws_viewer.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>

namespace tessera::integration {

namespace asio = boost::asio;
namespace beast = boost::beast;
using json = nlohmann::json;
using tcp = asio::ip::tcp;

// Every read and write of a test's viewer ends within this.
constexpr int io_limit_s = 30;

namespace {

// A message as it came: a text's JSON, or a frame's header and file.
WsFrame split(const std::string& bytes, bool text) {
    WsFrame out;
    out.text = text;
    if (text) {
        out.header = json::parse(bytes);
        return out;
    }
    if (bytes.size() < 4)
        throw std::runtime_error("a frame message of " + std::to_string(bytes.size()) + " bytes");
    const std::uint32_t n =
        std::uint32_t(std::uint8_t(bytes[0])) << 24 | std::uint32_t(std::uint8_t(bytes[1])) << 16 |
        std::uint32_t(std::uint8_t(bytes[2])) << 8 | std::uint32_t(std::uint8_t(bytes[3]));
    out.header = json::parse(bytes.substr(4, n));
    out.image = bytes.substr(4 + n);
    return out;
}

}  // namespace

WsViewer::WsViewer(unsigned short port, const std::string& target, int receive_buffer) {
    tcp::resolver resolver(io_);
    auto& layer = beast::get_lowest_layer(ws_);
    layer.expires_after(std::chrono::seconds(io_limit_s));
    if (receive_buffer > 0) {
        // Before connecting, so that the window the peer sees is this small.
        layer.socket().open(tcp::v4());
        layer.socket().set_option(asio::socket_base::receive_buffer_size(receive_buffer));
    }
    const auto endpoints = resolver.resolve("127.0.0.1", std::to_string(port));
    layer.socket().connect(*endpoints.begin());
    // Blocking reads know no Beast deadline: the socket's own.
    const timeval limit{io_limit_s, 0};
    ::setsockopt(layer.socket().native_handle(), SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof limit);
    ws_.handshake("127.0.0.1:" + std::to_string(port), target);
}

WsFrame WsViewer::next(bool ack) {
    beast::flat_buffer buffer;
    ws_.read(buffer);
    WsFrame out = split(beast::buffers_to_string(buffer.data()), ws_.got_text());
    if (ack && !out.text) this->ack(out);
    return out;
}

void WsViewer::ack(const WsFrame& frame) { send(json{{"ack", frame.header["frame"]}}.dump()); }

WsFrame WsViewer::next_where(const std::function<bool(const json&)>& want, int limit) {
    for (int i = 0; i < limit; ++i) {
        WsFrame frame = next();
        if (!frame.text && want(frame.header)) return frame;
    }
    ADD_FAILURE() << "no such frame within " << limit << " messages";
    return {};
}

void WsViewer::send(const std::string& text) {
    ws_.text(true);
    ws_.write(asio::buffer(text));
}

}  // namespace tessera::integration
