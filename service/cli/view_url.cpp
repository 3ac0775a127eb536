#include "view_url.hpp"

#include <regex>
#include <stdexcept>

namespace tessera::cli {
namespace {

constexpr const char* expected = "expected http://HOST:PORT/v1/sessions/ID";

[[noreturn]] void refuse(std::string_view url, const std::string& why) {
    throw std::invalid_argument("SESSION_URL: got \"" + std::string(url) + "\": " + why + ", " +
                                expected);
}

}  // namespace

std::string SessionUrl::websocket_target() const { return "/v1/sessions/" + session + "/ws"; }

std::string SessionUrl::origin() const {
    const bool v6 = host.find(':') != std::string::npos;
    return "http://" + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

SessionUrl parse_session_url(std::string_view url) {
    if (url.starts_with("https://")) refuse(url, "the viewer speaks plain HTTP only");
    if (!url.starts_with("http://")) refuse(url, "no http:// scheme");
    // Session ids are the API's own ([A-Za-z0-9_-]); a host is a name, an
    // IPv4 address or a bracketed IPv6 address.
    static const std::regex form(
        R"(http://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+)(?::(\d{1,5}))?/v1/sessions/([A-Za-z0-9_-]+)/?)");
    std::cmatch m;
    if (!std::regex_match(url.data(), url.data() + url.size(), m, form)) {
        refuse(url, "not a session's URL");
    }
    SessionUrl out;
    out.host = m[1].str();
    if (out.host.front() == '[') out.host = out.host.substr(1, out.host.size() - 2);
    if (m[2].matched) {
        const int port = std::stoi(m[2].str());
        if (port < 1 || port > 65535) {
            refuse(url, "port " + m[2].str() + " is outside 1 to 65535");
        }
        out.port = static_cast<unsigned short>(port);
    }
    out.session = m[3].str();
    return out;
}

}  // namespace tessera::cli
