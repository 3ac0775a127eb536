// The kinds of stream a connection may become: as sinks of a stream
// source's messages, a WebSocket (frames out as binary messages, the
// client's text messages in) and a multipart HTTP response (MJPEG), each
// writing one message at a time on its connection's strand and keeping the
// newest frame waiting, never a queue; and a response body that a function
// writes as it goes, each write waited for. Private to the HTTP server.
#pragma once

#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>
#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "tessera/server/stream.hpp"

namespace tessera::server {

// One of the server's max_connections, held by a connection and then by
// the stream it becomes, given back when the last of them ends.
using Slot = std::shared_ptr<void>;

// Accepts the WebSocket upgrade `request` on `stream` and serves `source`
// on it; text messages from the client reach the source on `pool`.
void start_websocket(boost::beast::tcp_stream stream, std::shared_ptr<StreamSource> source,
                     boost::asio::thread_pool& pool, Slot slot,
                     boost::beast::http::request<boost::beast::http::string_body> request);

// Answers with a multipart response of `content_type` (HTTP `version`,
// as 11 for 1.1) and serves `source` on it; a write that takes longer than
// `write_timeout` ends it.
void start_multipart(boost::beast::tcp_stream stream, std::shared_ptr<StreamSource> source,
                     std::chrono::milliseconds write_timeout, Slot slot, unsigned version,
                     const std::string& content_type);

// Answers with a response of `content_type` whose body `body` writes on a
// thread of `pool`, each write waited for (a write that takes longer than
// `write_timeout` ends it), until it returns; then closes the connection.
void start_body(boost::beast::tcp_stream stream, std::function<void(const StreamCall&)> body,
                boost::asio::thread_pool& pool, std::chrono::milliseconds write_timeout, Slot slot,
                unsigned version, const std::string& content_type);

}  // namespace tessera::server
