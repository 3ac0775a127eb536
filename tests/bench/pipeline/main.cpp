// tessera-bench-pipeline: the distributed frame loop measured on real
// tessera-server and tessera-worker processes. Flags in, cases run one after
// another on one server per render backend, a table (and JSON lines) out.
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "composite_cases.hpp"
#include "imbalance.hpp"
#include "options.hpp"
#include "server_process.hpp"
#include "session_run.hpp"

namespace {

namespace fs = std::filesystem;
using tessera::bench::Options;
using tessera::bench::parse_size;
using tessera::bench::RunTiming;
using tessera::bench::SessionResult;
using tessera::bench::SessionSpec;
using Json = nlohmann::ordered_json;
using std::chrono::milliseconds;

// The convergence criterion for the load equalizer.
constexpr double converged_imbalance = 1.15;
// Frames the final imbalance is averaged over: long enough to smooth one
// slow frame of a loaded machine, short enough to be "final".
constexpr std::size_t final_frames = 10;

struct ConfigCase {
    const char* file;
    int clients;
};

const std::vector<ConfigCase> two_d_configs{
    {"1-window.eqc", 1}, {"2D-2.eqc", 2}, {"2D-3.eqc", 3}, {"2D-4.eqc", 4}};
const std::vector<ConfigCase> db_configs{
    {"1-window.eqc", 1}, {"DB-2-ds.eqc", 2}, {"DB-3-ds.eqc", 3}, {"DB-4-ds.eqc", 4}};
// Time multiplexing: P clients draw every P-th frame whole, P frames under way.
const std::vector<ConfigCase> dplex_configs{
    {"1-window.eqc", 1}, {"DPlex-2.eqc", 2}, {"DPlex-3.eqc", 3}};

const std::vector<std::string> stage_order{"clear", "draw",       "readback", "compress",
                                           "wait",  "decompress", "assemble"};

double rounded(double v, int digits) {
    const double scale = std::pow(10.0, digits);
    return std::round(v * scale) / scale;
}

Json stages_json(const SessionResult& r) {
    Json stages = Json::object();
    for (const auto& stage : stage_order) {
        if (const auto it = r.stages_ms.find(stage); it != r.stages_ms.end()) {
            stages[stage] = rounded(it->second, 3);
        }
    }
    for (const auto& [stage, ms] : r.stages_ms) {
        if (!stages.contains(stage)) stages[stage] = rounded(ms, 3);
    }
    return stages;
}

// Splits "COLOR/DEPTH" (DB codecs); a lone "COLOR" has raw depth.
std::pair<std::string, std::string> codec_pair(const std::string& text) {
    const auto slash = text.find('/');
    if (slash == std::string::npos) return {text, "raw"};
    return {text.substr(0, slash), text.substr(slash + 1)};
}

std::string load_average() {
    std::ifstream in("/proc/loadavg");
    std::string one, five, fifteen;
    in >> one >> five >> fifteen;
    return one + " " + five + " " + fifteen;
}

class Bench {
public:
    Bench(const Options& options, std::ostream& table, std::ostream& lines)
        : o_(options), table_(table), lines_(lines) {}

    int failures() const { return failures_; }
    int cases() const { return cases_; }

    void run() {
        table_ << "tessera-bench-pipeline: " << o_.width << "x" << o_.height << ", "
               << std::thread::hardware_concurrency() << " CPUs, load average " << load_average()
               << "\n";
        for (const auto& backend : o_.backends) {
            const bool fig23 = wanted("fig23");
            const bool latency = wanted("latency") && backend == "synthetic";
            const bool lb = wanted("load_equalizer") && backend == "vtk";
            const bool interactive = wanted("interactive");
            if (!fig23 && !latency && !lb && !interactive) continue;
            guarded("server for " + backend, [&] {
                ServerScope server(o_, backend, 4);
                if (fig23) run_fig23(server, backend);
                if (latency) run_latency(server, backend);
                if (lb) run_load_equalizer(server, backend);
                if (interactive) run_interactive(server, backend);
            });
        }
        // The other benchmarks name their backend; the load equalizer needs
        // VTK's geometry and latency the synthetic pipeline, whatever
        // --backends says.
        if (wanted("load_equalizer") && !has_backend("vtk")) {
            guarded("server for vtk", [&] {
                ServerScope server(o_, "vtk", 4);
                run_load_equalizer(server, "vtk");
            });
        }
        if (wanted("latency") && !has_backend("synthetic")) {
            guarded("server for synthetic", [&] {
                ServerScope server(o_, "synthetic", 4);
                run_latency(server, "synthetic");
            });
        }
        if (wanted("composite")) {
            guarded("server for composite", [&] {
                const int most = *std::max_element(o_.participants.begin(), o_.participants.end());
                ServerScope server(o_, "synthetic", most);
                run_composite(server);
            });
        }
    }

private:
    struct ServerScope {
        fs::path logs;
        std::unique_ptr<tessera::bench::ServerProcess> process;
        ServerScope(const Options& o, const std::string& backend, int workers) {
            logs = fs::temp_directory_path() /
                   ("tessera-bench-pipeline-" + std::to_string(getpid()) + "-" + backend);
            fs::remove_all(logs);
            fs::create_directories(logs);
            tessera::bench::ServerOptions s;
            s.executable = o.server_bin;
            s.workers = workers;
            s.backend = backend == "vtk" ? o.vtk_backend : backend;
            s.log_folder = logs;
            s.log_level = o.log_level;
            spdlog::info("starting {} with {} {} agents", o.server_bin.string(), workers,
                         s.backend);
            // Four workers each bringing up VTK and a GL context on a loaded
            // 2-core machine take tens of seconds; two minutes is a failure.
            process = std::make_unique<tessera::bench::ServerProcess>(s, milliseconds(120000));
        }
        ~ServerScope() {
            process.reset();
            std::error_code ignored;
            fs::remove_all(logs, ignored);
        }
    };

    bool wanted(const std::string& bench) const {
        return std::find(o_.benches.begin(), o_.benches.end(), bench) != o_.benches.end();
    }
    bool has_backend(const std::string& backend) const {
        return std::find(o_.backends.begin(), o_.backends.end(), backend) != o_.backends.end();
    }

    void guarded(const std::string& what, const std::function<void()>& run) {
        try {
            run();
        } catch (const std::exception& e) {
            ++failures_;
            spdlog::error("{}: {}", what, e.what());
        }
    }

    RunTiming timing() const {
        RunTiming t;
        t.warmup = std::chrono::duration<double>(o_.warmup);
        t.measure = std::chrono::duration<double>(o_.seconds);
        return t;
    }

    SessionSpec spec(const std::string& config) const {
        SessionSpec s;
        s.config = o_.configs / config;
        s.scene = o_.scene;
        s.width = o_.width;
        s.height = o_.height;
        s.orbit_degrees_per_frame = o_.orbit;
        s.latency = o_.latency;
        return s;
    }

    // One session; counted as failed when it rendered no frame in its window.
    std::optional<SessionResult> measure(ServerScope& server, const SessionSpec& s,
                                         const RunTiming& t, const std::string& what) {
        ++cases_;
        std::optional<SessionResult> result;
        guarded(what, [&] {
            server.process->check_alive();
            const auto* process = server.process.get();
            result = tessera::bench::run_session(
                {server.process->port(), server.process->admin_token()}, s, t, [process] {
                    return tessera::bench::CpuTimes{process->server_cpu_seconds(),
                                                    process->agents_cpu_seconds()};
                });
            tessera::bench::wait_for_free_pipes(
                {server.process->port(), server.process->admin_token()}, milliseconds(10000));
            if (result->window_frames == 0 || result->sampled == 0) {
                throw std::runtime_error("no frame finished in the measurement window");
            }
        });
        return result;
    }

    void row(const std::string& bench, const std::string& mode, const std::string& backend,
             int clients, const std::string& codec, const std::string& extra,
             const SessionResult& r) {
        std::ostringstream line;
        line << std::left << std::setw(8) << bench << " " << std::setw(5) << mode << " "
             << std::setw(9) << backend << " " << clients << "  " << std::setw(16) << codec << " "
             << std::setw(10) << extra << std::right << std::fixed << std::setprecision(1)
             << std::setw(7) << r.fps << " FPS ";
        for (const auto& stage : stage_order) {
            const auto it = r.stages_ms.find(stage);
            line << " " << std::setw(7) << std::setprecision(2)
                 << (it == r.stages_ms.end() ? 0.0 : it->second);
        }
        line << " " << std::setw(7) << std::setprecision(2) << r.frame_ms;
        line << "  " << std::setw(9) << std::setprecision(0) << r.bytes_per_frame / 1024 << " KiB"
             << "  " << std::setw(6) << std::setprecision(1) << r.server_cpu_ms << " "
             << std::setw(6) << r.agents_cpu_ms << "  " << r.window_frames << " frames ("
             << r.sampled << " with statistics)\n";
        table_ << line.str() << std::flush;
    }

    void stage_header() {
        table_ << "bench    mode  backend   n  codec            extra          fps     ";
        for (const auto& stage : stage_order) table_ << " " << std::setw(7) << stage.substr(0, 7);
        table_ << "   frame  bytes/frame  cpu: server agents  (ms per frame: per stage the "
                  "busiest channel's; frame: issue to last report; cpu: CPU time per frame)\n";
    }

    void run_fig23(ServerScope& server, const std::string& backend) {
        stage_header();
        for (const auto& mode : o_.modes) {
            const auto& configs = mode == "2D"   ? two_d_configs
                                  : mode == "DB" ? db_configs
                                                 : dplex_configs;
            const auto& codecs = mode == "DB" ? o_.db_codecs : o_.codecs;
            for (const auto& config : configs) {
                if (std::find(o_.clients.begin(), o_.clients.end(), config.clients) ==
                    o_.clients.end()) {
                    continue;
                }
                for (const auto& codec : codecs) {
                    auto s = spec(config.file);
                    if (mode == "DB") {
                        std::tie(s.color_codec, s.depth_codec) = codec_pair(codec);
                    } else {
                        s.color_codec = codec;
                    }
                    const auto r =
                        measure(server, s, timing(),
                                "fig23 " + mode + " " + backend + " " + config.file + " " + codec);
                    if (!r) continue;
                    row("fig23", mode, backend, config.clients, codec, "", *r);
                    Json j;
                    j["bench"] = "fig23";
                    j["mode"] = mode;
                    j["backend"] = backend;
                    j["clients"] = config.clients;
                    j["width"] = o_.width;
                    j["height"] = o_.height;
                    j["codec"] = codec;
                    j["fps"] = rounded(r->fps, 2);
                    j["stages_ms"] = stages_json(*r);
                    j["bytes_per_frame"] = std::llround(r->bytes_per_frame);
                    emit(j);
                }
            }
        }
    }

    // Per config: orbiting at full quality and at the interactive quality
    // (the same camera path, one after the other on one server), then
    // moved on demand and left to rest for its still.
    void run_interactive(ServerScope& server, const std::string& backend) {
        stage_header();
        for (const auto& config : o_.interactive_configs) {
            auto s = spec(config);
            s.scene = o_.interactive_scene;
            const std::string what = "interactive " + backend + " " + config;
            const auto full = measure(server, s, timing(), what + " full quality");
            s.interactive = tessera::bench::InteractiveSpec{
                o_.resolution_scale, o_.lod, o_.sample_distance_scale, o_.still_after_ms};
            const auto moving = measure(server, s, timing(), what + " moving");
            if (!full || !moving) continue;
            row("interact", "", backend, 0, config, "full", *full);
            row("interact", "", backend, 0, config, "moving", *moving);
            std::optional<tessera::bench::StillResult> still;
            ++cases_;
            guarded(what + " still", [&] {
                still = tessera::bench::measure_still(
                    {server.process->port(), server.process->admin_token()}, s, o_.moves, timing());
                tessera::bench::wait_for_free_pipes(
                    {server.process->port(), server.process->admin_token()}, milliseconds(10000));
            });
            if (!still) continue;
            table_ << fmt::format(
                "interactive {} {}: {:.1f} FPS moving, {:.1f} at full quality "
                "({:.2f}x); still {:.0f} ms after the last move (rest {} ms), "
                "a move's frame {:.0f} ms\n",
                backend, config, moving->fps, full->fps, moving->fps / full->fps, still->still_ms,
                o_.still_after_ms, still->moving_frame_ms);
            Json j;
            j["bench"] = "interactive";
            j["config"] = config;
            j["backend"] = backend;
            j["width"] = o_.width;
            j["height"] = o_.height;
            j["moving_fps"] = rounded(moving->fps, 2);
            j["full_fps"] = rounded(full->fps, 2);
            j["vs_full"] = rounded(moving->fps / full->fps, 3);
            j["still_ms"] = rounded(still->still_ms, 1);
            j["still_after_ms"] = o_.still_after_ms;
            j["moving_frame_ms"] = rounded(still->moving_frame_ms, 1);
            j["quality"] = {{"resolution_scale", o_.resolution_scale},
                            {"lod", o_.lod},
                            {"sample_distance_scale", o_.sample_distance_scale}};
            j["moving_stages_ms"] = stages_json(*moving);
            emit(j);
        }
    }

    void run_latency(ServerScope& server, const std::string& backend) {
        stage_header();
        const std::vector<std::pair<std::string, ConfigCase>> cases{{"2D", {"2D-4.eqc", 4}},
                                                                    {"DB", {"DB-4-ds.eqc", 4}}};
        for (const auto& [mode, config] : cases) {
            if (std::find(o_.modes.begin(), o_.modes.end(), mode) == o_.modes.end()) continue;
            for (std::uint32_t latency = 0; latency <= 2; ++latency) {
                auto s = spec(config.file);
                s.latency = latency;
                const auto r = measure(server, s, timing(),
                                       fmt::format("latency {} {} {}", mode, config.file, latency));
                if (!r) continue;
                row("latency", mode, backend, config.clients, s.color_codec + "/" + s.depth_codec,
                    "latency " + std::to_string(latency), *r);
                Json j;
                j["bench"] = "latency";
                j["mode"] = mode;
                j["backend"] = backend;
                j["clients"] = config.clients;
                j["width"] = o_.width;
                j["height"] = o_.height;
                j["config"] = config.file;
                j["latency"] = latency;
                j["fps"] = rounded(r->fps, 2);
                j["stages_ms"] = stages_json(*r);
                j["bytes_per_frame"] = std::llround(r->bytes_per_frame);
                emit(j);
            }
        }
    }

    void run_load_equalizer(ServerScope& server, const std::string& backend) {
        RunTiming t = timing();
        // Convergence is counted from the first frame, so no warm-up; the
        // window runs at least lb_frames frames for the final imbalance.
        t.warmup = std::chrono::duration<double>(0);
        t.min_frames = o_.lb_frames;
        Json j;
        j["bench"] = "load_equalizer";
        j["mode"] = "2D";
        j["backend"] = backend;
        j["clients"] = 4;
        j["width"] = o_.width;
        j["height"] = o_.height;
        j["scene"] = o_.lb_scene.filename().string();
        j["bound"] = converged_imbalance;
        bool complete = true;
        for (const auto& [key, config] : std::vector<std::pair<std::string, std::string>>{
                 {"equalized", "2D-4-lb.eqc"}, {"static", "2D-4.eqc"}}) {
            auto s = spec(config);
            s.scene = o_.lb_scene;
            s.camera = o_.lb_camera;
            // Nearly static: every frame is drawn again, the cost stays where it is.
            s.orbit_degrees_per_frame = o_.lb_orbit;
            const auto r = measure(server, s, t, "load_equalizer " + config);
            if (!r) {
                complete = false;
                continue;
            }
            const auto converge =
                tessera::bench::frames_to_converge(r->frames, 4, converged_imbalance);
            const auto final_ratio = tessera::bench::final_imbalance(r->frames, 4, final_frames);
            const auto median = tessera::bench::final_median_imbalance(r->frames, 4, final_frames);
            const auto within = tessera::bench::first_within(r->frames, 4, converged_imbalance);
            const auto splits_ratio = tessera::bench::split_imbalance(r->frames, 4, final_frames);
            Json part;
            part["config"] = config;
            part["fps"] = rounded(r->fps, 2);
            part["frames"] = r->frames.size();
            part["frames_to_converge"] = converge ? Json(*converge) : Json(nullptr);
            part["final_imbalance"] = final_ratio ? Json(rounded(*final_ratio, 3)) : Json(nullptr);
            part["final_median_imbalance"] = median ? Json(rounded(*median, 3)) : Json(nullptr);
            part["first_frame_within"] = within ? Json(*within) : Json(nullptr);
            part["split_imbalance"] =
                splits_ratio ? Json(rounded(*splits_ratio, 3)) : Json(nullptr);
            const auto spread = tessera::bench::draw_spread(r->frames, final_frames);
            Json spread_json = Json::object();
            double widest = 0;
            for (const auto& [channel, ratio] : spread) {
                spread_json[channel] = rounded(ratio, 3);
                widest = std::max(widest, ratio);
            }
            part["draw_spread"] = spread_json;
            Json draws = Json::array();
            std::size_t listed = 0;
            for (auto it = r->frames.rbegin(); it != r->frames.rend() && listed < final_frames;
                 ++it, ++listed) {
                Json ms = Json::object();
                for (const auto& [channel, seconds] : it->second.channel_draw) {
                    ms[channel] = rounded(seconds * 1000, 2);
                }
                draws.insert(draws.begin(), ms);
            }
            part["last_draws_ms"] = draws;
            part["stages_ms"] = stages_json(*r);
            Json ratios = Json::array();
            for (const auto& [number, frame] : r->frames) {
                const auto ratio = tessera::bench::imbalance(frame, 4);
                ratios.push_back(ratio ? Json(rounded(*ratio, 3)) : Json(nullptr));
            }
            part["imbalance"] = ratios;
            if (!r->frames.empty() && !r->frames.rbegin()->second.splits.empty()) {
                part["splits"] = r->frames.rbegin()->second.splits.begin()->second;
            }
            j[key] = part;
            table_ << fmt::format(
                "load_equalizer 2D {} 4 clients {}x{} {} on {}: {:.1f} FPS, {} (first frame "
                "within: {}), final slowest/fastest draw {} (median {}) over the last {} frames "
                "({} frames seen); one channel's own slowest/fastest draw over them up to {:.3f}; "
                "the splits' (each channel's median draw) slowest/fastest {}{}\n",
                backend, o_.width, o_.height, config, o_.lb_scene.filename().string(), r->fps,
                converge ? fmt::format("converged to <= {} after {} frames", converged_imbalance,
                                       *converge)
                         : fmt::format("never stayed <= {}", converged_imbalance),
                within ? std::to_string(*within) : std::string("none"),
                final_ratio ? fmt::format("{:.3f}", *final_ratio) : std::string("n/a"),
                median ? fmt::format("{:.3f}", *median) : std::string("n/a"), final_frames,
                r->frames.size(), widest,
                splits_ratio ? fmt::format("{:.3f}", *splits_ratio) : std::string("n/a"),
                part.contains("splits") ? ", splits " + part["splits"].get<std::string>()
                                        : std::string());
        }
        if (complete) emit(j);
    }

    // Every schedule on synthetic channels whose draws are skipped: what a
    // frame costs is readback, transfer and compositing. Each case beside
    // the memcpy bound of its bytes and, where IceT runs, IceT's frame.
    void run_composite(ServerScope& server) {
        const fs::path folder = server.logs / "composite";
        fs::create_directories(folder);
        table_ << "composite schedule     n  size       op    density  ms/frame  latency   "
                  "MiB/frame  bound_ms  vs_bound  icet_ms  vs_icet\n";
        for (const auto& size : o_.sizes) {
            const auto [width, height] = parse_size(size, "--sizes");
            for (const auto& op : o_.ops) {
                for (const auto& density : o_.densities) {
                    for (const auto& schedule : o_.schedules) {
                        for (const int n : o_.participants) {
                            run_composite_case(server, folder,
                                               {schedule, n, width, height, op, density});
                        }
                    }
                }
            }
        }
    }

    void run_composite_case(ServerScope& server, const fs::path& folder,
                            const tessera::bench::CompositeCase& c) {
        const std::string name = fmt::format("{}-{}-{}x{}-{}-{}", c.schedule, c.participants,
                                             c.width, c.height, c.op, c.density);
        SessionSpec s;
        s.config = folder / (name + ".eqc");
        s.scene = folder / (name + ".json");
        std::ofstream(s.config) << tessera::bench::composite_config(c);
        std::ofstream(s.scene) << tessera::bench::composite_scene(c);
        s.width = c.width;
        s.height = c.height;
        s.color_codec = "raw";
        s.depth_codec = "raw";
        s.orbit_degrees_per_frame = 0;
        // An image's color and depth: large enough that caches do not flatter memcpy.
        const double bandwidth =
            tessera::bench::memcpy_bandwidth(std::size_t(c.width) * std::size_t(c.height) * 8);
        const auto r = measure(server, s, timing(), "composite " + name);
        if (!r) return;
        const double ms = 1000 / r->fps;
        const double bound_ms = 1000 * r->bytes_per_frame / bandwidth;
        Json j;
        j["bench"] = "composite";
        j["schedule"] = c.schedule;
        j["participants"] = c.participants;
        j["width"] = c.width;
        j["height"] = c.height;
        j["op"] = c.op;
        j["density"] = c.density;
        j["ms_per_frame"] = rounded(ms, 3);
        j["latency_ms"] = rounded(r->frame_ms, 3);
        j["bytes_per_frame"] = std::llround(r->bytes_per_frame);
        j["memcpy_gb_per_s"] = rounded(bandwidth / 1e9, 2);
        j["bound_ms"] = rounded(bound_ms, 3);
        j["vs_bound"] = rounded(ms / bound_ms, 2);
        j["stages_ms"] = stages_json(*r);
        j["server_cpu_ms"] = rounded(r->server_cpu_ms, 3);
        j["agents_cpu_ms"] = rounded(r->agents_cpu_ms, 3);
        std::string icet = "      -        -";
        if (!o_.icet.empty()) {
            std::string why;
            if (const auto icet_ms =
                    tessera::bench::icet_frame_ms(o_.icet, o_.icet_build, c, why)) {
                j["icet_ms"] = rounded(*icet_ms, 3);
                j["vs_icet"] = rounded(ms / *icet_ms, 2);
                icet = fmt::format("{:7.2f}  {:7.2f}", *icet_ms, ms / *icet_ms);
            } else {
                spdlog::warn("composite {}: no IceT figure: {}", name, why);
            }
        }
        table_ << fmt::format(
                      "composite {:<12} {:>2}  {:<9}  {:<5} {:<7}  {:8.2f}  {:7.2f}  {:10.1f}  "
                      "{:8.2f}  {:8.2f}  {}\n",
                      c.schedule, c.participants, fmt::format("{}x{}", c.width, c.height), c.op,
                      c.density, ms, r->frame_ms, r->bytes_per_frame / (1 << 20), bound_ms,
                      ms / bound_ms, icet)
               << std::flush;
        emit(j);
    }

    void emit(const Json& j) {
        if (o_.json) lines_ << j.dump() << "\n" << std::flush;
    }

    const Options& o_;
    std::ostream& table_;
    std::ostream& lines_;
    int failures_ = 0;
    int cases_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
    Options o;
    try {
        if (const auto exit_code = parse_options(argc, argv, o)) return *exit_code;
    } catch (const std::exception& e) {
        std::cerr << "tessera-bench-pipeline: " << e.what() << "\n";
        return 1;
    }
    spdlog::set_default_logger(spdlog::stderr_color_mt("tessera-bench-pipeline"));
    spdlog::set_level(spdlog::level::from_str(o.log_level));
    try {
        Bench bench(o, o.json ? std::cerr : std::cout, std::cout);
        bench.run();
        if (bench.failures() > 0) {
            spdlog::error("{} of {} cases failed", bench.failures(), bench.cases());
            return 1;
        }
    } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
        return 1;
    }
    return 0;
}
