// Where `tessera view` finds a session: its URL as the HTTP API names it,
// http://HOST:PORT/v1/sessions/ID, taken apart into what the WebSocket
// connection needs.
#pragma once

#include <string>
#include <string_view>

namespace tessera::cli {

struct SessionUrl {
    std::string host;  // a name, an IPv4 address or an IPv6 address without brackets
    unsigned short port = 80;
    std::string session;

    // The request target of the session's WebSocket.
    std::string websocket_target() const;
    // http://HOST:PORT, for messages.
    std::string origin() const;
};

// Throws std::invalid_argument naming the URL, what is wrong with it and
// the form expected.
SessionUrl parse_session_url(std::string_view url);

}  // namespace tessera::cli
