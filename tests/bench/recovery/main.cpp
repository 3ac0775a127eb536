// tessera-bench-recovery: a continuous session on a real tessera-server
// whose agents are killed (SIGKILL) one at a time while they render part of
// it; for each kill, when the server said the agent was lost, when the
// session ran again (placed again on a free agent, or degraded to go on
// without the lost one: --on-lost-agent), and when its next frame was
// done, all from the moment of the kill. A fresh agent joins after each
// kill, so that one is always free; a degraded session is closed after
// its next frame and opened again whole for the next kill. The server runs
// with its default heartbeat timeouts. Figures per kill as JSON lines,
// then their median, 99th percentile and maximum.
#include <fmt/format.h>
#include <google/protobuf/util/time_util.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "api_call.hpp"
#include "server_process.hpp"
#include "tessera/v1/service.pb.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = tessera::v1;
using std::chrono::milliseconds;
using WallClock = std::chrono::system_clock;
using Json = nlohmann::ordered_json;

struct Options {
    int kills = 5;
    std::string config = "2D-2.eqc";
    std::string scene = "sphere.json";
    std::string backend = "synthetic";
    int width = 640, height = 512;
    int pipes = 2;  // of the config: the agents the session holds
    std::string on_lost_agent = "replace";
    fs::path server_bin;
    // Polling the session this often bounds how late a frame is seen.
    milliseconds poll{10};
    milliseconds give_up{60000};
};

std::string read_text(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error(file.string() + ": cannot open");
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

template <class Out>
Out call(const tessera::bench::ServerProcess& server, const std::string& method,
         const std::string& target, const std::string& body = {}) {
    return tessera::bench::api_call<Out>(server.port(), server.admin_token(), method, target, body);
}

double ms_since(WallClock::time_point from, const google::protobuf::Timestamp& at) {
    const auto ns = google::protobuf::util::TimeUtil::TimestampToNanoseconds(at);
    return double(ns - std::chrono::duration_cast<std::chrono::nanoseconds>(from.time_since_epoch())
                           .count()) /
           1e6;
}

double ms_since(WallClock::time_point from) {
    return std::chrono::duration<double, std::milli>(WallClock::now() - from).count();
}

struct Kill {
    std::string agent;
    std::string recovery;  // replaced or degraded, as the session's events say
    double lost_ms = 0, resumed_ms = 0, next_frame_ms = 0;
    std::uint64_t last_frame_before = 0, first_frame_after = 0;
};

Kill kill_one(tessera::bench::ServerProcess& server, const std::string& id, const Options& o) {
    const std::string target = "/v1/sessions/" + id;
    Kill k;
    const auto listed = call<v1::ListNodesResponse>(server, "GET", "/v1/nodes");
    for (const auto& node : listed.nodes()) {
        if (node.pipes_size() > 0 && node.pipes(0).holder() == id) k.agent = node.name();
    }
    if (k.agent.empty()) throw std::runtime_error("no agent holds a pipe of " + id);
    k.last_frame_before = call<v1::SessionStats>(server, "GET", target + "/stats").frames_done();
    const auto killed = WallClock::now();
    server.kill_agent(k.agent);
    std::optional<v1::Session> resumed;
    while (ms_since(killed) < double(o.give_up.count())) {
        const auto now = call<v1::Session>(server, "GET", target);
        if (now.state() == "failed") throw std::runtime_error(id + " failed: " + now.error());
        // The session keeps its last events only: those of this kill are
        // the ones after it.
        for (const auto& event : now.events()) {
            if (ms_since(killed, event.time()) < 0) continue;
            if (event.kind() == v1::SESSION_EVENT_KIND_AGENT_LOST) {
                k.lost_ms = ms_since(killed, event.time());
            }
            if (event.kind() == v1::SESSION_EVENT_KIND_REPLACED) k.recovery = "replaced";
            if (event.kind() == v1::SESSION_EVENT_KIND_DEGRADED) k.recovery = "degraded";
            if (event.kind() == v1::SESSION_EVENT_KIND_RESUMED) {
                k.resumed_ms = ms_since(killed, event.time());
                k.first_frame_after = event.frame();
                resumed = now;
            }
        }
        if (resumed) break;
        std::this_thread::sleep_for(o.poll);
    }
    if (!resumed)
        throw std::runtime_error(
            fmt::format("{} did not resume within {} ms", id, o.give_up.count()));
    while (ms_since(killed) < double(o.give_up.count())) {
        const auto stats = call<v1::SessionStats>(server, "GET", target + "/stats");
        if (stats.frames_size() > 0 &&
            stats.frames(stats.frames_size() - 1).frame() >= k.first_frame_after) {
            k.next_frame_ms = ms_since(killed);
            return k;
        }
        std::this_thread::sleep_for(o.poll);
    }
    throw std::runtime_error(id + " resumed but finished no frame");
}

int alive(const tessera::bench::ServerProcess& server) {
    int n = 0;
    const auto listed = call<v1::ListNodesResponse>(server, "GET", "/v1/nodes");
    for (const auto& node : listed.nodes()) {
        n += node.state() == "alive";
    }
    return n;
}

double quantile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[std::size_t(q * double(v.size() - 1) + 0.5)];
}

int run(const Options& o) {
    const fs::path logs =
        fs::temp_directory_path() / ("tessera-bench-recovery-" + std::to_string(getpid()));
    fs::create_directories(logs);
    tessera::bench::ServerOptions s;
    s.executable = o.server_bin;
    // The session's agents and a free one; each kill is followed by a
    // fresh free one.
    s.workers = o.pipes + 1;
    s.backend = o.backend;
    s.log_folder = logs;
    tessera::bench::ServerProcess server(s, milliseconds(120000));
    const fs::path configs = fs::path(TESSERA_SOURCE_DIR) / "configs";
    const Json body = {
        {"config_text", read_text(configs / o.config)},
        {"scene_inline", read_text(configs / "scenes" / o.scene)},
        {"width", o.width},
        {"height", o.height},
        {"continuous", true},
        {"orbit_degrees_per_frame", 1},
        {"on_lost_agent",
         o.on_lost_agent == "degrade" ? "LOST_AGENT_POLICY_DEGRADE" : "LOST_AGENT_POLICY_REPLACE"}};
    const bool degrade = o.on_lost_agent == "degrade";
    std::string id = call<v1::Session>(server, "POST", "/v1/sessions", body.dump()).id();
    std::vector<double> lost, resumed, next_frame;
    for (int i = 0; i < o.kills; ++i) {
        // Before each kill: frames coming, and a free agent to place on.
        const auto started = WallClock::now();
        const std::string stats = "/v1/sessions/" + id + "/stats";
        const auto done_before = call<v1::SessionStats>(server, "GET", stats).frames_done();
        while (call<v1::SessionStats>(server, "GET", stats).frames_done() < done_before + 5 ||
               alive(server) < o.pipes + 1) {
            if (ms_since(started) > double(o.give_up.count())) {
                throw std::runtime_error(id + " renders no frames, or the free agent never came");
            }
            std::this_thread::sleep_for(o.poll);
        }
        const Kill k = kill_one(server, id, o);
        server.join_agent(fmt::format("spare-{}", i + 1));
        if (degrade) {
            (void)call<v1::Session>(server, "DELETE", "/v1/sessions/" + id);
            while (alive(server) < o.pipes + 1) {
                if (ms_since(started) > double(o.give_up.count())) {
                    throw std::runtime_error("the fresh agent never came");
                }
                std::this_thread::sleep_for(o.poll);
            }
            id = call<v1::Session>(server, "POST", "/v1/sessions", body.dump()).id();
        }
        std::cout << Json{{"kill", i + 1},
                          {"agent", k.agent},
                          {"config", o.config},
                          {"recovery", k.recovery},
                          {"backend", o.backend},
                          {"lost_ms", k.lost_ms},
                          {"resumed_ms", k.resumed_ms},
                          {"next_frame_ms", k.next_frame_ms},
                          {"frames_done_before", k.last_frame_before},
                          {"first_frame_after", k.first_frame_after}}
                         .dump()
                  << std::endl;
        lost.push_back(k.lost_ms);
        resumed.push_back(k.resumed_ms);
        next_frame.push_back(k.next_frame_ms);
    }
    (void)call<v1::Session>(server, "DELETE", "/v1/sessions/" + id);
    auto figures = [](const std::vector<double>& v) {
        return fmt::format("{:.0f} / {:.0f} / {:.0f}", quantile(v, 0.5), quantile(v, 0.99),
                           quantile(v, 1));
    };
    std::cout << fmt::format(
        "{} kills, {} on {} agents ({}, {}), ms from the kill, median / p99 / max: lost {}, "
        "running again {}, next frame done {}\n",
        o.kills, o.config, o.pipes, o.backend, degrade ? "degraded" : "placed again", figures(lost),
        figures(resumed), figures(next_frame));
    std::error_code ignored;
    fs::remove_all(logs, ignored);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{"How long a session stalls when one of its agents is killed"};
    app.add_option("--kills", o.kills, "agents killed, one after another")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    app.add_option("--config", o.config, "a config under configs/")->capture_default_str();
    app.add_option("--pipes", o.pipes, "the pipes the config takes")
        ->check(CLI::Range(1, 16))
        ->capture_default_str();
    app.add_option("--on-lost-agent", o.on_lost_agent,
                   "the session's policy: replace (on the free agent) or degrade")
        ->check(CLI::IsMember({"replace", "degrade"}))
        ->capture_default_str();
    app.add_option("--scene", o.scene, "a scene under configs/scenes/")->capture_default_str();
    app.add_option("--backend", o.backend, "the agents' render backend")
        ->check(CLI::IsMember({"synthetic", "egl", "osmesa"}))
        ->capture_default_str();
    app.add_option("--server-bin", o.server_bin, "tessera-server (default: beside this program)");
    CLI11_PARSE(app, argc, argv);
    if (o.server_bin.empty()) {
        o.server_bin = fs::read_symlink("/proc/self/exe").parent_path() / "tessera-server";
    }
    spdlog::set_level(spdlog::level::warn);
    try {
        return run(o);
    } catch (const std::exception& e) {
        std::cerr << "tessera-bench-recovery: " << e.what() << "\n";
        return 1;
    }
}
