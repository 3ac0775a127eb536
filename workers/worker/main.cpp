// tessera-worker: flags in, tessera_render out.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <exception>

#include "tessera/render/standalone.hpp"

int main(int argc, char** argv) {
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
    render->add_option("--backend", backend, "egl, osmesa or glfw")
        ->check(CLI::IsMember({"egl", "osmesa", "glfw"}));
    render->add_option("--out", options.out, "the destination's color (PNG)")->required();
    render->add_option("--depth-out", options.depth_out, "the destination's depth (EXR)");
    render->add_option("--stats", options.stats, "task statistics (JSON)");

    CLI11_PARSE(app, argc, argv);
    spdlog::set_level(spdlog::level::from_str(log_level));
    try {
        if (!window.empty()) options.window = tessera::render::parse_window_size(window);
        options.backend = tessera::render::parse_backend(backend);
        tessera::render::render_standalone(options);
    } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
        return 1;
    }
    return 0;
}
