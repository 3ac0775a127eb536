#include "options.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <regex>
#include <stdexcept>

namespace tessera::bench {

namespace {

fs::path self_folder() {
    std::error_code error;
    const auto self = fs::read_symlink("/proc/self/exe", error);
    if (error) throw std::runtime_error("cannot read /proc/self/exe: " + error.message());
    return self.parent_path();
}

}  // namespace

std::pair<int, int> parse_size(const std::string& text, const std::string& option) {
    static const std::regex size(R"((\d{1,5})x(\d{1,5}))");
    std::smatch m;
    if (!std::regex_match(text, m, size)) {
        throw std::invalid_argument(option + ": got \"" + text +
                                    "\", expected WIDTHxHEIGHT such as 1280x1024");
    }
    return {std::stoi(m[1]), std::stoi(m[2])};
}

std::optional<int> parse_options(int argc, char** argv, Options& o) {
    CLI::App app{
        "Tessera pipeline benchmark: frame rate, stage times and bytes of the distributed "
        "frame loop (Fig. 23), the load equalizer on an unbalanced scene, and config latency "
        "(Fig. 28a), and every compositing schedule against IceT, on a tessera-server with local "
        "agents"};
    const fs::path source = TESSERA_SOURCE_DIR;
    o.configs = source / "configs";
    o.scene = source / "configs/scenes/sphere.json";
    o.lb_scene = source / "configs/scenes/corner.json";
    o.interactive_scene = source / "configs/scenes/dragon.json";
    app.add_option("--server-bin", o.server_bin, "tessera-server (default: beside this program)");
    app.add_option("--configs", o.configs, "the folder of the sample configs")
        ->check(CLI::ExistingDirectory)
        ->capture_default_str();
    app.add_option("--scene", o.scene, "the scene of the vtk backend's fig23 cases")
        ->check(CLI::ExistingFile)
        ->capture_default_str();
    app.add_option("--lb-scene", o.lb_scene, "the unbalanced scene of the load equalizer bench")
        ->check(CLI::ExistingFile)
        ->capture_default_str();
    app.add_option("--lb-camera", o.lb_camera, "its camera preset")->capture_default_str();
    app.add_option("--window", o.window, "every window this size, WIDTHxHEIGHT")
        ->capture_default_str();
    app.add_option("--codecs", o.codecs, "2D: color codecs of the output frames")
        ->delimiter(',')
        ->capture_default_str();
    app.add_option("--db-codecs", o.db_codecs, "DB: COLOR/DEPTH codecs of the output frames")
        ->delimiter(',')
        ->capture_default_str();
    app.add_option("--backends", o.backends, "synthetic (no GL) and/or vtk")
        ->delimiter(',')
        ->check(CLI::IsMember({"synthetic", "vtk"}))
        ->capture_default_str();
    app.add_option("--vtk-backend", o.vtk_backend, "the agents' GL backend for vtk")
        ->check(CLI::IsMember({"egl", "osmesa"}))
        ->capture_default_str();
    app.add_option("--modes", o.modes, "fig23: 2D, DB and/or DPlex (time multiplexing)")
        ->delimiter(',')
        ->check(CLI::IsMember({"2D", "DB", "DPlex"}))
        ->capture_default_str();
    app.add_option("--benches", o.benches, "fig23, load_equalizer, latency, composite, interactive")
        ->delimiter(',')
        ->check(CLI::IsMember({"fig23", "load_equalizer", "latency", "composite", "interactive"}))
        ->capture_default_str();
    app.add_option("--interactive-scene", o.interactive_scene,
                   "interactive: the scene, orbited and moved")
        ->check(CLI::ExistingFile)
        ->capture_default_str();
    app.add_option("--interactive-configs", o.interactive_configs, "interactive: the configs")
        ->delimiter(',')
        ->capture_default_str();
    app.add_option("--resolution-scale", o.resolution_scale,
                   "interactive: the fraction of each side drawn while moving")
        ->check(CLI::Range(0.1, 1.0))
        ->capture_default_str();
    app.add_option("--lod", o.lod, "interactive: the fraction of triangles drawn while moving")
        ->check(CLI::Range(0.001, 1.0))
        ->capture_default_str();
    app.add_option("--sample-distance-scale", o.sample_distance_scale,
                   "interactive: volumes' sample distance times this while moving")
        ->check(CLI::Range(1.0, 16.0))
        ->capture_default_str();
    app.add_option("--still-after-ms", o.still_after_ms, "interactive: the rest before the still")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    app.add_option("--moves", o.moves, "interactive: camera moves before the rest")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    app.add_option("--schedules", o.schedules, "composite: the schedules")
        ->delimiter(',')
        ->check(CLI::IsMember({"direct_send", "binary_swap", "radix_k"}))
        ->capture_default_str();
    app.add_option("--participants", o.participants, "composite: the channel counts, 1 to 16")
        ->delimiter(',')
        ->check(CLI::Range(1, 16))
        ->capture_default_str();
    app.add_option("--sizes", o.sizes, "composite: the window sizes, WIDTHxHEIGHT")
        ->delimiter(',')
        ->capture_default_str();
    app.add_option("--ops", o.ops, "composite: depth and/or alpha")
        ->delimiter(',')
        ->check(CLI::IsMember({"depth", "alpha"}))
        ->capture_default_str();
    app.add_option("--densities", o.densities,
                   "composite: dense (every pixel of every channel) and/or sparse (a disk of a "
                   "quarter of the window)")
        ->delimiter(',')
        ->check(CLI::IsMember({"dense", "sparse"}))
        ->capture_default_str();
    app.add_option("--icet", o.icet,
                   "composite: IceT's icet-timing, run on every case's size, rank count, op and "
                   "density (default: ../shared/peers/icet/icet-timing beside the source when "
                   "there)");
    app.add_option("--icet-build-dir", o.icet_build, "where icet-timing builds IceT")
        ->capture_default_str();
    app.add_option("--clients", o.clients, "fig23: the render client counts to run, 1 to 4")
        ->delimiter(',')
        ->check(CLI::Range(1, 4))
        ->capture_default_str();
    app.add_option("--seconds", o.seconds, "measurement window of each case")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--warmup", o.warmup, "seconds skipped after a session's first frame")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--latency", o.latency,
                   "fig23 and load_equalizer: config latency of every session (default: each "
                   "config's)");
    app.add_option("--orbit", o.orbit, "degrees the camera turns per frame")->capture_default_str();
    app.add_option("--lb-frames", o.lb_frames, "frames the load equalizer cases run at least")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_flag("--json", o.json, "one JSON object per case on stdout (the table to stderr)");
    app.add_flag("--quick", o.quick,
                 "one small case of each bench; exit status 0 only if every case rendered frames");
    app.add_option("--log-level", o.log_level, "of this program and the server")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
        ->capture_default_str();
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    if (o.icet.empty()) {
        const fs::path beside = source.parent_path() / "shared/peers/icet/icet-timing";
        if (fs::exists(beside)) o.icet = beside;
    }
    if (o.quick) {
        // fig23 with two render clients on the synthetic backend; the
        // load equalizer still runs on vtk; one composite case of each op.
        o.window = "320x256";
        o.backends = {"synthetic"};
        o.clients = {2};
        o.codecs = {"lz4"};
        o.db_codecs = {"lz4/raw"};
        o.seconds = 0.5;
        o.warmup = 0.2;
        o.lb_frames = 8;
        o.schedules = {"binary_swap"};
        o.participants = {3};
        o.sizes = {"320x256"};
        o.ops = {"depth", "alpha"};
        o.densities = {"sparse"};
        o.icet.clear();
        o.interactive_scene = source / "configs/scenes/sphere.json";
        o.interactive_configs = {"DB-3-ds.eqc"};
        o.moves = 2;
        for (const char* bench : {"composite", "interactive"}) {
            if (std::find(o.benches.begin(), o.benches.end(), bench) == o.benches.end()) {
                o.benches.push_back(bench);
            }
        }
    }
    std::tie(o.width, o.height) = parse_size(o.window, "--window");
    for (const auto& size : o.sizes) (void)parse_size(size, "--sizes");
    if (o.server_bin.empty()) o.server_bin = self_folder() / "tessera-server";

    return std::nullopt;
}

}  // namespace tessera::bench
