// A WebSocket viewer of a session's frames, as the page is one: frames
// split into their header and file, each acknowledged once read (unless
// told not to), a deadline on every read so that a frame that never comes
// fails the test instead of hanging it. One helper for every test that
// watches a stream.
#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace tessera::integration {

struct WsFrame {
    nlohmann::json header;
    std::string image;
    bool text = false;  // a text message: `header` is its JSON
};

class WsViewer {
public:
    // Connects to `target` (path and query) on loopback `port`. A
    // `receive_buffer` other than 0 sizes the socket's kernel buffer: a
    // viewer that stops reading then holds back the server's writes at once.
    WsViewer(unsigned short port, const std::string& target, int receive_buffer = 0);

    // The next message; a frame is acknowledged at once unless `ack` is false.
    WsFrame next(bool ack = true);
    void ack(const WsFrame& frame);
    // The next binary frame for which `want` holds, within `limit` messages.
    WsFrame next_where(const std::function<bool(const nlohmann::json&)>& want, int limit = 200);
    void send(const std::string& text);

private:
    boost::asio::io_context io_;
    boost::beast::websocket::stream<boost::beast::tcp_stream> ws_{io_};
};

}  // namespace tessera::integration
