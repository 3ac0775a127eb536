// tessera-worker: flags in, tessera_render out.
#include <malloc.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <exception>
#include <filesystem>
#include <fstream>

#include "tessera/agent/agent.hpp"
#include "tessera/agent/pipe_probe.hpp"
#include "tessera/agent/render_client_process.hpp"
#include "tessera/render/compatibility.hpp"
#include "tessera/render/standalone.hpp"

namespace {

std::atomic<bool> stopping{false};

void request_stop(int) { stopping.store(true); }

int run_join(const tessera::agent::AgentOptions& options) {
    struct sigaction action {};
    action.sa_handler = request_stop;
    sigemptyset(&action.sa_mask);
    sigaction(SIGTERM, &action, nullptr);
    sigaction(SIGINT, &action, nullptr);
    // A render client that ended before it read its launch is told by its
    // exit status, not by a signal to the agent.
    signal(SIGPIPE, SIG_IGN);
    tessera::agent::run_agent(options, [] { return !stopping.load(); });
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    // Frames allocate buffers of megabytes each time; from fresh mmap
    // pages every one of them costs its page faults again, so they come
    // from the heap and stay there.
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    CLI::App app{"Tessera render worker"};
    app.require_subcommand(1);
    std::string log_level = "info";
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off");

    tessera::render::RenderOptions options;
    std::string window, backend = "egl";
    CLI::App* render = app.add_subcommand(
        "render", "execute every frame of a config's plan in this process, one thread per pipe");
    render->add_option("config", options.config, "the .eqc config")
        ->required()
        ->check(CLI::ExistingFile);
    render->add_option("--scene", options.scene, "the scene file (configs/scenes/*.json)")
        ->required()
        ->check(CLI::ExistingFile);
    render->add_option("--frames", options.frames, "frames to render")->check(CLI::PositiveNumber);
    render->add_option("--window", window, "every window this size, WIDTHxHEIGHT");
    render->add_option("--camera", options.camera, "a camera preset of the scene");
    render->add_option("--backend", backend, "egl, osmesa, glfw or synthetic (no GL)")
        ->check(CLI::IsMember({"egl", "osmesa", "glfw", "synthetic"}));
    render->add_option("--out", options.out, "the destination's color (PNG)")->required();
    render->add_option("--depth-out", options.depth_out, "the destination's depth (EXR)");
    render->add_option("--stats", options.stats, "task statistics (JSON)");

    std::filesystem::path corpus, corpus_scene, table;
    CLI::App* compatibility = app.add_subcommand(
        "compatibility",
        "parse, plan and render every config of a folder on the synthetic backend; write the "
        "table of how far each got (Markdown)");
    compatibility->add_option("folder", corpus, "a folder of .eqc configs")
        ->required()
        ->check(CLI::ExistingDirectory);
    compatibility->add_option("--scene", corpus_scene, "the scene file (configs/scenes/*.json)")
        ->required()
        ->check(CLI::ExistingFile);
    compatibility->add_option("--out", table, "the Markdown table")->required();

    tessera::agent::AgentOptions agent;
    int pipes = 1;
    std::string join_backend = "egl";
    CLI::App* join = app.add_subcommand("join", "join a tessera-server as an agent offering pipes");
    join->add_option("server", agent.server, "the server's worker endpoint, tcp://HOST:PORT")
        ->required();
    join->add_option("--join-token", agent.join_token,
                     "the server's join token (its DIR/join-token); better from the environment, "
                     "which other users cannot read")
        ->envname("TESSERA_JOIN_TOKEN")
        ->required();
    join->add_option("--name", agent.name, "this agent's name, unique on the server")->required();
    join->add_option("--pipes", pipes, "pipes to offer")->check(CLI::Range(1, 64));
    join->add_option("--backend", join_backend,
                     "the pipes' backend: egl, osmesa, glfw or synthetic (no GL)")
        ->check(CLI::IsMember({"egl", "osmesa", "glfw", "synthetic"}));
    join->add_option("--host", agent.host, "the host name to report (default: this host's)");
    join->add_option("--advertise", agent.advertise_host,
                     "the address the server and peers reach this agent's render clients at "
                     "(default: --host)");
    join->add_option("--shared-memory", agent.shared_memory,
                     "the memory file system that frame planes to processes of this host go "
                     "through")
        ->envname("TESSERA_SHARED_MEMORY")
        ->capture_default_str();

    // Started by an agent, one per session; not for people to run.
    CLI::App* render_client =
        app.add_subcommand("render-client", "one session's render client, run by an agent")
            ->group("");

    CLI11_PARSE(app, argc, argv);
    spdlog::set_level(spdlog::level::from_str(log_level));
    try {
        if (*render_client) {
            // Its standard output carries its status to the agent.
            spdlog::set_default_logger(spdlog::stderr_color_mt("tessera-render-client"));
            spdlog::set_level(spdlog::level::from_str(log_level));
            return tessera::agent::serve_render_client(STDIN_FILENO, STDOUT_FILENO);
        }
        if (*join) {
            // Logs on stderr: an agent's stdout is its parent's, often a server's.
            spdlog::set_default_logger(spdlog::stderr_color_mt("tessera-worker"));
            spdlog::set_level(spdlog::level::from_str(log_level));
            if (agent.host.empty()) agent.host = tessera::agent::this_host();
            agent.pipes = tessera::agent::host_pipes(pipes, join_backend);
            if (auto why = tessera::agent::probe(agent.pipes)) spdlog::warn("{}", *why);
            agent.render_client = std::filesystem::read_symlink("/proc/self/exe").string();
            return run_join(agent);
        }
        if (*compatibility) {
            const auto rows = tessera::render::check_compatibility(corpus, corpus_scene);
            std::ofstream out(table, std::ios::binary);
            out << tessera::render::compatibility_markdown(
                rows, "tessera-worker compatibility " + corpus.string() + " --scene " +
                          corpus_scene.string() + " --out " + table.string());
            if (!out.flush()) throw std::runtime_error(table.string() + ": cannot write the table");
            spdlog::info("wrote {}: {} configs", table.string(), rows.size());
            return 0;
        }
        if (!window.empty()) options.window = tessera::render::parse_window_size(window);
        options.backend = tessera::render::parse_backend(backend);
        tessera::render::render_standalone(options);
    } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
        return 1;
    }
    return 0;
}
