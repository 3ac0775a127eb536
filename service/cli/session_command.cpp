#include "session_command.hpp"

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/time_util.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <sstream>

#include "tessera/server/http_client.hpp"
#include "tessera/v1/service.pb.h"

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
        nlohmann::json body = {{"config_text", read_text(options.config, "config")},
                               {"scene_inline", read_text(options.scene, "scene")},
                               {"continuous", options.continuous},
                               {"share_pipes", options.share_pipes}};
        if (!options.camera.empty()) body["camera"] = options.camera;
        if (!options.color_codec.empty()) body["codec"] = options.color_codec;
        if (!options.depth_codec.empty()) body["depth_codec"] = options.depth_codec;
        if (options.orbit_degrees != 0) body["orbit_degrees_per_frame"] = options.orbit_degrees;
        if (options.latency) body["latency"] = *options.latency;
        if (!options.on_lost_agent.empty()) body["on_lost_agent"] = options.on_lost_agent;
        if (!options.interactive.empty()) {
            const auto& q = options.interactive;
            if (q.size() < 2 || q.size() > 3) {
                throw std::invalid_argument(
                    "--interactive: expected RESOLUTION_SCALE,LOD[,SAMPLE_DISTANCE_SCALE] such as "
                    "0.5,0.1,2, got " +
                    std::to_string(q.size()) + " numbers");
            }
            body["interactive"] = {{"resolution_scale", q[0]}, {"lod", q[1]}};
            if (q.size() == 3) body["interactive"]["sample_distance_scale"] = q[2];
        }
        if (!options.window.empty()) {
            const auto x = options.window.find('x');
            if (x == std::string::npos || x == 0 || x + 1 == options.window.size() ||
                options.window.find_first_not_of("0123456789x") != std::string::npos) {
                throw std::invalid_argument("--window: got \"" + options.window +
                                            "\", expected WIDTHxHEIGHT such as 1280x1024");
            }
            body["width"] = std::stoul(options.window.substr(0, x));
            body["height"] = std::stoul(options.window.substr(x + 1));
        }
        const auto response = api_call(options.server, "POST", "/v1/sessions", body.dump(),
                                       std::chrono::milliseconds(options.timeout_ms), "submit");
        out << nlohmann::json::parse(response.body).at("id").get<std::string>() << "\n";
        return 0;
    });
}

int run_frame(const FrameOptions& options, std::ostream& out, std::ostream& err) {
    return guarded(err, [&] {
        const auto extension = fs::path(options.out).extension().string();
        const bool jpeg = extension == ".jpg" || extension == ".jpeg";
        // The server bounds each request's wait; a longer one asks again
        // until its own time is up.
        constexpr int max_wait_per_request_ms = 60000;
        const auto deadline =
            std::chrono::steady_clock::now() + std::chrono::milliseconds(options.timeout_ms);
        server::HttpResponse response;
        do {
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                                  deadline - std::chrono::steady_clock::now())
                                  .count();
            const int wait = int(std::clamp<long long>(left, 1, max_wait_per_request_ms));
            std::string target = "/v1/sessions/" + options.session + "/frame." +
                                 (jpeg ? "jpg" : "png") + "?timeout_ms=" + std::to_string(wait);
            if (options.after) target += "&after=" + std::to_string(*options.after);
            if (options.destination != 0)
                target += "&destination=" + std::to_string(options.destination);
            // The server answers within the request's wait; the margin covers
            // encoding and the transfer. No frame in time (504) asks again.
            response = api_call(options.server, "GET", target, {},
                                std::chrono::milliseconds(wait + 10000), "frame", 504);
        } while (response.status == 504 && std::chrono::steady_clock::now() < deadline);
        if (response.status == 504) {
            throw std::runtime_error("frame: no frame within " +
                                     std::to_string(options.timeout_ms) + " ms: " + response.body);
        }
        std::ofstream file(options.out, std::ios::binary);
        file.write(response.body.data(), std::streamsize(response.body.size()));
        if (!file) throw std::runtime_error(options.out + ": cannot write the frame");
        out << "frame " << server::header(response, "Tessera-Frame").value_or("?") << " -> "
            << options.out << "\n";
        return 0;
    });
}

int run_sessions(const SessionsOptions& options, std::ostream& out, std::ostream& err) {
    return guarded(err, [&] {
        const auto response = api_call(options.server, "GET", "/v1/sessions", {},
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
                << (frames.is_string() ? frames.get<std::string>() : frames.dump());
            if (const auto error = s.value("error", ""); !error.empty())
                out << "  error: " << error;
            out << "\n";
            // What happened to it (an agent lost, the session placed again).
            for (const auto& e : s.value("events", nlohmann::json::array())) {
                std::string kind = e.value("kind", "");
                if (const std::string prefix = "SESSION_EVENT_KIND_"; kind.starts_with(prefix)) {
                    kind = kind.substr(prefix.size());
                }
                std::transform(kind.begin(), kind.end(), kind.begin(),
                               [](unsigned char c) { return char(std::tolower(c)); });
                const auto frame = e.value("frame", nlohmann::json("0"));
                out << "    " << e.value("time", "") << "  " << kind << "  frame "
                    << (frame.is_string() ? frame.get<std::string>() : frame.dump());
                if (const auto node = e.value("node", ""); !node.empty()) out << "  " << node;
                if (const auto detail = e.value("detail", ""); !detail.empty())
                    out << ": " << detail;
                out << "\n";
            }
        }
        return 0;
    });
}

int run_close(const SessionsOptions& options, std::ostream& out, std::ostream& err) {
    return guarded(err, [&] {
        const auto response = api_call(options.server, "DELETE", "/v1/sessions/" + options.session,
                                       {}, std::chrono::milliseconds(options.timeout_ms), "close");
        out << response.body << "\n";
        return 0;
    });
}

std::vector<std::string> lend_names() {
    std::vector<std::string> out;
    const auto* values = v1::Lend_descriptor();
    for (int i = 0; i < values->value_count(); ++i) {
        if (values->value(i)->number() == v1::LEND_UNSPECIFIED) continue;
        std::string name = values->value(i)->name().substr(std::string("LEND_").size());
        for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        out.push_back(std::move(name));
    }
    return out;
}

v1::Lend lend_of(const std::string& name) {
    std::string wire = "LEND_" + name;
    for (auto& c : wire) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    const auto* value = v1::Lend_descriptor()->FindValueByName(wire);
    if (!value || value->number() == v1::LEND_UNSPECIFIED) {
        std::string names;
        for (const auto& known : lend_names()) names += (names.empty() ? "" : ", ") + known;
        throw std::invalid_argument("--lend: got \"" + name + "\", expected one of " + names);
    }
    return static_cast<v1::Lend>(value->number());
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
        request.set_lend(lend_of(options.lend));
        std::string body;
        (void)pbu::MessageToJsonString(request, &body);
        const auto response = api_call(options.server, "POST", "/v1/reservations", body,
                                       std::chrono::milliseconds(options.timeout_ms), "reserve");
        v1::Reservation made;
        if (!pbu::JsonStringToMessage(response.body, &made).ok()) {
            throw std::runtime_error("reserve: the answer is no Reservation");
        }
        out << made.id() << "  " << pbu::TimeUtil::ToString(made.start()) << " to "
            << pbu::TimeUtil::ToString(made.end());
        if (!made.guaranteed()) out << "  not guaranteed: " << made.shortfall();
        out << "\n";
        return 0;
    });
}

}  // namespace tessera::cli
