// `tessera`: the user's command line. Parses flags and hands over to the
// commands; everything else lives in libraries.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "plan_command.hpp"
#include "status_command.hpp"

int main(int argc, char** argv) {
    CLI::App app{"Tessera: distributed parallel rendering"};
    app.require_subcommand(1);
    std::string log_level = "warn";
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));

    tessera::cli::PlanOptions plan;
    std::string window;
    auto* plan_command = app.add_subcommand("plan", "print the plan of one frame of a config");
    plan_command->fallthrough();
    plan_command->add_option("CONFIG", plan.config, "the .eqc config file")->required();
    plan_command->add_option("--frame", plan.frame, "the frame number");
    plan_command->add_option("--window", window, "make every window WxH pixels")
        ->check(CLI::Validator(
            [](const std::string& text) {
                return tessera::cli::parse_window_size(text) ? std::string()
                                                             : "expected WxH, e.g. 1280x1024";
            },
            "WxH"));
    plan_command->add_flag("--json", plan.json, "print the plan as JSON");

    tessera::cli::StatusOptions status;
    auto* status_command = app.add_subcommand("status", "list a server's agents and their pipes");
    status_command->fallthrough();
    status_command->add_option("--server", status.server, "the server's endpoint, tcp://HOST:PORT")
        ->required();
    status_command->add_flag("--json", status.json, "print the status as JSON");
    status_command->add_option("--timeout-ms", status.timeout_ms, "how long to wait for the reply")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();

    CLI11_PARSE(app, argc, argv);

    spdlog::set_default_logger(spdlog::stderr_color_mt("tessera"));
    spdlog::set_level(spdlog::level::from_str(log_level));
    if (*status_command) return tessera::cli::run_status(status, std::cout, std::cerr);
    if (!window.empty()) plan.window = tessera::cli::parse_window_size(window);
    return tessera::cli::run_plan(plan, std::cout, std::cerr);
}
