#include "session_command.hpp"

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/time_util.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <regex>
#include <sstream>

#include "tessera/server/control_client.hpp"
#include "tessera/server/http_client.hpp"
#include "tessera/server/protocol.hpp"

namespace tessera::cli {
namespace {

namespace fs = std::filesystem;

std::string read_text(const std::string& file, const char* what) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error(file + ": cannot open the " + std::string(what));
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

void print_sessions(const v1::SessionsReply& reply, bool json, std::ostream& out) {
    if (json) {
        std::string text;
        google::protobuf::util::JsonPrintOptions options;
        options.add_whitespace = true;
        (void)google::protobuf::util::MessageToJsonString(reply, &text, options);
        out << text;
        return;
    }
    for (const auto& s : reply.sessions()) {
        out << s.session_id() << "  " << server::state_name(s.state()) << "  frames "
            << s.frames_done() << "  latency " << s.latency();
        if (s.frames_per_second() > 0) out << "  " << s.frames_per_second() << " FPS";
        if (!s.error().empty()) out << "  error: " << s.error();
        out << "\n";
    }
}

// An http:// server is asked through its HTTP API; anything else is a
// control endpoint (tcp://).
struct HttpServer {
    std::string host;
    unsigned short port = 0;
    std::string api_key;
};

std::optional<HttpServer> http_server(const std::string& server, const std::string& api_key) {
    static const std::regex url(R"(http://([^:/]+):(\d{1,5})/?)");
    std::smatch m;
    if (server.rfind("http://", 0) != 0) return std::nullopt;
    if (!std::regex_match(server, m, url) || std::stoi(m[2]) > 65535) {
        throw std::invalid_argument("--server: got \"" + server +
                                    "\", expected http://HOST:PORT or tcp://HOST:PORT");
    }
    if (api_key.empty()) {
        throw std::invalid_argument("--api-key: an http:// server needs one (or $TESSERA_API_KEY)");
    }
    return HttpServer{m[1], static_cast<unsigned short>(std::stoi(m[2])), api_key};
}

// The response of a call, or the API's error as an exception.
server::HttpResponse call(const HttpServer& at, const std::string& method,
                          const std::string& target, const std::string& body,
                          std::chrono::milliseconds timeout, const std::string& what) {
    server::HttpClient client(at.host, at.port, timeout);
    client.set_bearer(at.api_key);
    auto response = client.send(method, target, body);
    if (response.status >= 300) {
        std::string reason = response.body;
        try {
            const auto error = nlohmann::json::parse(response.body);
            reason =
                error.at("code").get<std::string>() + ": " + error.at("message").get<std::string>();
        } catch (const std::exception&) {
            // Not the API's error body: the raw text says what happened.
        }
        throw std::runtime_error(what + ": http://" + at.host + ":" + std::to_string(at.port) +
                                 " answered " + std::to_string(response.status) + " " + reason);
    }
    return response;
}

template <class F>
int guarded(std::ostream& err, F&& run) {
    try {
        return run();
    } catch (const std::exception& e) {
        err << "tessera: " << e.what() << "\n";
        return 1;
    }
}

}  // namespace

int run_submit(const SubmitOptions& options, std::ostream& out, std::ostream& err) {
    return guarded(err, [&] {
        if (auto http = http_server(options.server, options.api_key)) {
            nlohmann::json body = {{"config_text", read_text(options.config, "config")},
                                   {"scene_inline", read_text(options.scene, "scene")},
                                   {"continuous", options.continuous},
                                   {"share_pipes", options.share_pipes}};
            if (!options.camera.empty()) body["camera"] = options.camera;
            if (!options.color_codec.empty()) body["codec"] = options.color_codec;
            if (options.latency) body["latency"] = *options.latency;
            if (!options.window.empty()) {
                const auto x = options.window.find('x');
                if (x == std::string::npos) {
                    throw std::invalid_argument("--window: got \"" + options.window +
                                                "\", expected WIDTHxHEIGHT such as 1280x1024");
                }
                body["width"] = std::stoul(options.window.substr(0, x));
                body["height"] = std::stoul(options.window.substr(x + 1));
            }
            if (!options.depth_codec.empty() || options.orbit_degrees != 0) {
                throw std::invalid_argument(
                    "--depth-codec and --orbit: only over a tcp:// control endpoint");
            }
            const auto response = call(*http, "POST", "/v1/sessions", body.dump(),
                                       std::chrono::milliseconds(options.timeout_ms), "submit");
            out << nlohmann::json::parse(response.body).at("id").get<std::string>() << "\n";
            return 0;
        }
        auto message = server::envelope();
        auto* open = message.mutable_open_session();
        open->set_config_name(fs::path(options.config).filename().string());
        open->set_config_text(read_text(options.config, "config"));
        open->set_scene_name(fs::path(options.scene).filename().string());
        open->set_scene_json(read_text(options.scene, "scene"));
        open->set_scene_directory(fs::absolute(options.scene).parent_path().string());
        open->set_camera_preset(options.camera);
        if (!options.window.empty()) {
            static const std::regex size(R"((\d{1,5})x(\d{1,5}))");
            std::smatch m;
            if (!std::regex_match(options.window, m, size)) {
                throw std::invalid_argument("--window: got \"" + options.window +
                                            "\", expected WIDTHxHEIGHT such as 1280x1024");
            }
            open->set_width(std::uint32_t(std::stoul(m[1])));
            open->set_height(std::uint32_t(std::stoul(m[2])));
        }
        open->set_color_codec(options.color_codec);
        open->set_depth_codec(options.depth_codec);
        if (options.latency) open->set_latency(*options.latency);
        open->set_continuous(options.continuous);
        open->set_share_pipes(options.share_pipes);
        open->set_orbit_degrees_per_frame(options.orbit_degrees);
        const auto reply = server::request(options.server, message,
                                           std::chrono::milliseconds(options.timeout_ms), "submit");
        if (!reply.message.has_session_opened()) {
            throw std::runtime_error("submit: the server answered with no session");
        }
        out << reply.message.session_opened().session_id() << "\n";
        return 0;
    });
}

int run_frame(const FrameOptions& options, std::ostream& out, std::ostream& err) {
    return guarded(err, [&] {
        if (auto http = http_server(options.server, options.api_key)) {
            const auto extension = fs::path(options.out).extension().string();
            const bool jpeg = extension == ".jpg" || extension == ".jpeg";
            std::string target = "/v1/sessions/" + options.session + "/frame." +
                                 (jpeg ? "jpg" : "png") +
                                 "?timeout_ms=" + std::to_string(options.timeout_ms);
            if (options.after) target += "&after=" + std::to_string(*options.after);
            const auto response =
                call(*http, "GET", target, {},
                     std::chrono::milliseconds(options.timeout_ms + 10000), "frame");
            std::ofstream file(options.out, std::ios::binary);
            file.write(response.body.data(), std::streamsize(response.body.size()));
            if (!file) throw std::runtime_error(options.out + ": cannot write the frame");
            out << "frame " << server::header(response, "Tessera-Frame").value_or("?") << " -> "
                << options.out << "\n";
            return 0;
        }
        auto message = server::envelope();
        auto* request = message.mutable_frame_request();
        request->set_session_id(options.session);
        if (options.after) request->set_after(*options.after);
        request->set_timeout_ms(std::uint32_t(options.timeout_ms));
        request->set_destination(options.destination);
        const auto extension = fs::path(options.out).extension().string();
        if (extension == ".jpg" || extension == ".jpeg") request->set_format("jpeg");
        // The server answers within the request's timeout; the margin covers
        // encoding and the transfer.
        const auto reply =
            server::request(options.server, message,
                            std::chrono::milliseconds(options.timeout_ms + 10000), "frame");
        if (!reply.message.has_frame_reply() || reply.parts.size() != 1) {
            throw std::runtime_error("frame: the server answered with no image");
        }
        std::ofstream file(options.out, std::ios::binary);
        file.write(reply.parts.front().data(), std::streamsize(reply.parts.front().size()));
        if (!file) throw std::runtime_error(options.out + ": cannot write the frame");
        const auto& frame = reply.message.frame_reply();
        out << "frame " << frame.frame() << " " << frame.width() << "x" << frame.height() << " -> "
            << options.out << "\n";
        return 0;
    });
}

int run_sessions(const SessionsOptions& options, std::ostream& out, std::ostream& err) {
    return guarded(err, [&] {
        if (auto http = http_server(options.server, options.api_key)) {
            const auto response = call(*http, "GET", "/v1/sessions", {},
                                       std::chrono::milliseconds(options.timeout_ms), "sessions");
            if (options.json) {
                out << response.body << "\n";
                return 0;
            }
            for (const auto& s :
                 nlohmann::json::parse(response.body).value("sessions", nlohmann::json::array())) {
                // The JSON mapping writes 64-bit counts as strings.
                const auto frames = s.value("frames_done", nlohmann::json("0"));
                out << s.value("id", "") << "  " << s.value("state", "") << "  frames "
                    << (frames.is_string() ? frames.get<std::string>() : frames.dump()) << "\n";
            }
            return 0;
        }
        auto message = server::envelope();
        message.mutable_sessions_request();
        const auto reply = server::request(
            options.server, message, std::chrono::milliseconds(options.timeout_ms), "sessions");
        print_sessions(reply.message.sessions_reply(), options.json, out);
        return 0;
    });
}

int run_close(const SessionsOptions& options, std::ostream& out, std::ostream& err) {
    return guarded(err, [&] {
        if (auto http = http_server(options.server, options.api_key)) {
            const auto response = call(*http, "DELETE", "/v1/sessions/" + options.session, {},
                                       std::chrono::milliseconds(options.timeout_ms), "close");
            out << response.body << "\n";
            return 0;
        }
        auto message = server::envelope();
        message.mutable_close_session()->set_session_id(options.session);
        const auto reply = server::request(options.server, message,
                                           std::chrono::milliseconds(options.timeout_ms), "close");
        print_sessions(reply.message.sessions_reply(), options.json, out);
        return 0;
    });
}

int run_reserve(const ReserveOptions& options, std::ostream& out, std::ostream& err) {
    namespace pbu = google::protobuf::util;
    return guarded(err, [&] {
        v1::CreateReservationRequest request;
        request.set_pipes(options.pipes);
        for (const auto& pipe : options.pipe_ids) request.add_pipe_ids(pipe);
        google::protobuf::Timestamp start = pbu::TimeUtil::GetCurrentTime();
        if (!options.start.empty() && !pbu::TimeUtil::FromString(options.start, &start)) {
            throw std::invalid_argument("--start: got \"" + options.start +
                                        "\", expected RFC 3339 such as 2026-12-13T17:00:00Z");
        }
        if (!(options.minutes > 0)) throw std::invalid_argument("--minutes: expected above 0");
        *request.mutable_start() = start;
        *request.mutable_end() =
            start + pbu::TimeUtil::MillisecondsToDuration(std::int64_t(options.minutes * 60000));
        v1::Reservation made;
        if (auto http = http_server(options.server, options.api_key)) {
            std::string body;
            (void)pbu::MessageToJsonString(request, &body);
            const auto response = call(*http, "POST", "/v1/reservations", body,
                                       std::chrono::milliseconds(options.timeout_ms), "reserve");
            const auto status = pbu::JsonStringToMessage(response.body, &made);
            if (!status.ok()) throw std::runtime_error("reserve: the answer is no Reservation");
        } else {
            auto message = server::envelope();
            *message.mutable_create_reservation() = request;
            const auto reply = server::request(
                options.server, message, std::chrono::milliseconds(options.timeout_ms), "reserve");
            if (!reply.message.has_reservation()) {
                throw std::runtime_error("reserve: the server answered with no reservation");
            }
            made = reply.message.reservation();
        }
        out << made.id() << "  " << pbu::TimeUtil::ToString(made.start()) << " to "
            << pbu::TimeUtil::ToString(made.end()) << "\n";
        return 0;
    });
}

}  // namespace tessera::cli
