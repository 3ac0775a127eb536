// tessera-server: flags in, the control server and its local workers wired
// together; the logic lives in tessera_server.
#include <malloc.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <tuple>

#include "tessera/server/control_server.hpp"
#include "tessera/server/credentials.hpp"
#include "tessera/server/grpc_server.hpp"
#include "tessera/server/http_routes.hpp"
#include "tessera/server/http_server.hpp"
#include "tessera/server/local_workers.hpp"

namespace {

std::atomic<bool> stopping{false};

void request_stop(int) { stopping.store(true); }

// No token given: the one in DIR/`name` (made there the first time,
// readable by this user alone), or, with no data folder, a new one for
// this run, which main prints once the server listens.
std::string token_of(const std::string& data, const std::string& name, bool& print) {
    if (data.empty()) {
        print = true;
        return tessera::server::make_api_key();
    }
    const auto file = std::filesystem::path(data) / name;
    if (std::ifstream in(file); in) {
        std::string token;
        std::getline(in, token);
        if (token.empty()) throw std::runtime_error(file.string() + ": empty, expected a token");
        spdlog::info("{}: in {}", name, file.string());
        return token;
    }
    const std::string token = tessera::server::make_api_key();
    std::ofstream out(file);
    // Private before the token is in it.
    std::filesystem::permissions(
        file, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    out << token << "\n";
    out.close();
    if (!out) throw std::runtime_error("cannot write " + file.string());
    spdlog::info("{}: made, in {}", name, file.string());
    return token;
}

}  // namespace

int main(int argc, char** argv) {
    // Frames allocate buffers of megabytes each time; from fresh mmap
    // pages every one of them costs its page faults again, so they come
    // from the heap and stay there.
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    CLI::App app{"Tessera server: the resource inventory of worker agents"};
    std::string log_level = "info";
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
    tessera::server::ControlServerOptions options;
    app.add_option("--workers", options.endpoint,
                   "where agents join, tcp://HOST:PORT (port 0: a free one)")
        ->capture_default_str();
    int local_workers = 0;
    app.add_option("--local-workers", local_workers, "agents to start on this host")
        ->check(CLI::NonNegativeNumber);
    int local_pipes = 1;
    app.add_option("--local-pipes", local_pipes, "pipes of each local agent")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    std::string local_backend = "egl";
    app.add_option("--local-backend", local_backend,
                   "the local agents' render backend: egl, osmesa or synthetic")
        ->capture_default_str();
    app.add_option("--advertise", options.advertise_host,
                   "the address render clients reach this server at (default: the --workers host)");
    int interval_ms = static_cast<int>(options.heartbeat_interval.count());
    int timeout_ms = static_cast<int>(options.heartbeat_timeout.count());
    app.add_option("--heartbeat-interval-ms", interval_ms, "how often agents heartbeat")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--heartbeat-timeout-ms", timeout_ms, "silence after which an agent is lost")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    int frame_timeout_ms = static_cast<int>(options.frame_timeout.count());
    app.add_option("--frame-timeout-ms", frame_timeout_ms,
                   "a frame under way this long has a hung render client: the session's render "
                   "clients start again")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    std::string handover = "migrate";
    app.add_option("--reservation-handover", handover,
                   "at a reservation's start, other applications' sessions on its pipes are "
                   "placed again elsewhere (migrate) or ended (end)")
        ->check(CLI::IsMember({"migrate", "end"}))
        ->capture_default_str();
    int handover_warning_s = static_cast<int>(options.handover_warning.count());
    app.add_option("--handover-warning-s", handover_warning_s,
                   "this long before a session's pipes go to a reservation, its events say so")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    std::string listen;
    auto* listen_option = app.add_option(
        "--listen", listen,
        "where the HTTP API listens, HOST:PORT (port 0: a free one); unset: no HTTP");
    std::string grpc_listen;
    app.add_option("--grpc-listen", grpc_listen,
                   "where the API listens for gRPC (HTTP/2 without TLS), HOST:PORT (port 0: a "
                   "free one); unset: a free port on the --listen host")
        ->needs(listen_option);
    std::string configs = TESSERA_CONFIGS_DIR;
    app.add_option(
           "--configs", configs,
           "where the HTTP API finds sample configs (NAME.eqc) and scenes (scenes/NAME.json)")
        ->capture_default_str();
    std::string data;
    app.add_option("--data", data,
                   "where the state lives (DIR/tessera.db: applications, reservations, sessions); "
                   "unset: in memory only");
    std::string admin_token;
    app.add_option("--admin-token", admin_token,
                   "the admin's bearer token for the HTTP API; unset: DIR/admin-token, made once")
        ->envname("TESSERA_ADMIN_TOKEN");
    std::string metrics_token;
    std::string join_token;
    app.add_option("--join-token", join_token,
                   "the secret agents join with (tessera-worker join --join-token); unset: "
                   "DIR/join-token, made once")
        ->envname("TESSERA_JOIN_TOKEN");
    app.add_option("--metrics-token", metrics_token,
                   "a bearer token that may read /metrics and nothing else; unset: only the admin "
                   "token may")
        ->envname("TESSERA_METRICS_TOKEN");
    app.add_option("--max-queued", options.max_queued,
                   "sessions that may wait for pipes at once; more are refused")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-sessions-per-application", options.max_sessions_per_application,
                   "sessions an application may have queued or open at once (429 beyond)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-reservations-per-application", options.max_reservations_per_application,
                   "reservations an application may hold at once (429 beyond)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-window-side", options.max_window_side,
                   "pixels per side of any window a session may have, requested or configured")
        ->check(CLI::Range(16u, 65536u))
        ->capture_default_str();
    tessera::server::HttpServerOptions http_options;
    app.add_option("--max-connections", http_options.max_connections,
                   "HTTP connections open at once, streams included (503 beyond)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    std::string web = TESSERA_WEB_DIR;
    app.add_option("--web", web, "the web page's files, served at / (empty: no page)")
        ->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    if (timeout_ms <= interval_ms) {
        std::cerr << "--heartbeat-timeout-ms " << timeout_ms
                  << " must exceed --heartbeat-interval-ms " << interval_ms << "\n";
        return 2;
    }
    options.heartbeat_interval = std::chrono::milliseconds(interval_ms);
    options.heartbeat_timeout = std::chrono::milliseconds(timeout_ms);
    options.frame_timeout = std::chrono::milliseconds(frame_timeout_ms);
    options.handover_warning = std::chrono::seconds(handover_warning_s);
    options.reservation_handover = handover == "end"
                                       ? tessera::server::ControlServerOptions::Handover::end
                                       : tessera::server::ControlServerOptions::Handover::migrate;

    spdlog::set_default_logger(spdlog::stderr_color_mt("tessera-server"));
    spdlog::set_level(spdlog::level::from_str(log_level));

    struct sigaction action {};
    action.sa_handler = request_stop;
    sigemptyset(&action.sa_mask);
    sigaction(SIGTERM, &action, nullptr);
    sigaction(SIGINT, &action, nullptr);
    // A file grown past the process's size limit is a failed write the
    // state store reports (503 on writes, recovery later), not a kill.
    signal(SIGXFSZ, SIG_IGN);

    // Everything this server writes (the state store, the tokens) is its
    // user's alone.
    umask(077);
    try {
        if (!data.empty()) {
            namespace fs = std::filesystem;
            fs::create_directories(data);
            fs::permissions(data, fs::perms::owner_all, fs::perm_options::replace);
            options.state_file = fs::path(data) / "tessera.db";
            // A store made by an older server, or copied in, is made
            // private too, with its journal files.
            for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
                const fs::path file = options.state_file.string() + suffix;
                if (fs::exists(file)) {
                    fs::permissions(file, fs::perms::owner_read | fs::perms::owner_write,
                                    fs::perm_options::replace);
                }
            }
        }
        bool print_token = false;
        const std::string token =
            admin_token.empty() ? token_of(data, "admin-token", print_token) : admin_token;
        options.admin_token_hash = tessera::server::key_hash(token);
        bool print_join_token = false;
        options.join_token =
            join_token.empty() ? token_of(data, "join-token", print_join_token) : join_token;
        if (!metrics_token.empty()) {
            options.metrics_token_hash = tessera::server::key_hash(metrics_token);
        }
        tessera::server::ControlServer server(options);
        std::cout << "workers: " << server.endpoint() << std::endl;
        tessera::server::ApiCounters counters;
        std::optional<tessera::server::Routes> routes;
        std::optional<tessera::server::HttpServer> http;
        std::optional<tessera::server::GrpcServer> grpc;
        if (!listen.empty()) {
            std::tie(http_options.host, http_options.port) = tessera::server::parse_listen(listen);
            tessera::server::GrpcServerOptions grpc_options;
            grpc_options.host = http_options.host;
            if (!grpc_listen.empty()) {
                std::tie(grpc_options.host, grpc_options.port) =
                    tessera::server::parse_listen(grpc_listen);
            }
            grpc_options.max_threads = http_options.handler_threads;
            grpc_options.message_limit = http_options.body_limit;
            grpc_options.idle_timeout = http_options.read_timeout;
            tessera::server::RoutesOptions routes_options;
            routes_options.control = server.operator_link();
            routes_options.keys = server.keys();
            routes_options.configs = configs;
            routes_options.web = web;
            routes_options.body_limit = http_options.body_limit;
            // Half the handler threads at most wait for frames; the other
            // half answer the rest of the API meanwhile.
            routes_options.max_waiting_frames = http_options.handler_threads / 2;
            routes.emplace(routes_options, counters);
            http.emplace(
                http_options,
                [&](const tessera::server::HttpRequest& request,
                    const tessera::server::RequestContext& context) {
                    return routes->handle(request, context);
                },
                counters,
                [&](const tessera::server::HttpRequest& request,
                    const tessera::server::RequestContext& context) {
                    return routes->stream(request, context);
                });
            std::cout << "http: " << http->url() << std::endl;
            grpc.emplace(grpc_options, *routes, counters);
            std::cout << "grpc: " << grpc->address() << std::endl;
            if (print_token) std::cout << "admin token: " << token << std::endl;
        }
        if (print_join_token) std::cout << "join token: " << options.join_token << std::endl;
        std::optional<tessera::server::LocalWorkers> workers;
        if (local_workers > 0) {
            workers.emplace(tessera::server::worker_beside_this_executable(),
                            tessera::server::connectable(server.endpoint()), options.join_token,
                            local_workers, local_pipes, local_backend, log_level);
        }
        server.run([&] {
            if (workers) workers->reap();
            return !stopping.load();
        });
        spdlog::info("stopping");
        if (routes) routes->shutdown();
        grpc.reset();
        http.reset();
        if (workers) workers->stop(std::chrono::milliseconds(3000));
    } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
        return 1;
    }
    return 0;
}
