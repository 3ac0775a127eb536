// `tessera`: the user's command line. Parses flags and hands over to the
// commands; everything else lives in libraries.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <map>

#include "plan_command.hpp"
#include "session_command.hpp"
#include "status_command.hpp"
#include "view_command.hpp"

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
    auto* status_command = app.add_subcommand("status", "list a server's nodes and their pipes");
    status_command->fallthrough();
    status_command->add_flag("--json", status.json, "print the status as JSON");
    status_command->add_option("--timeout-ms", status.timeout_ms, "how long to wait for the reply")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();

    tessera::cli::SubmitOptions submit;
    auto* submit_command =
        app.add_subcommand("submit", "open a session on a server; prints its id");
    submit_command->add_option("CONFIG", submit.config, "the .eqc config file")->required();
    submit_command->add_option("--scene", submit.scene, "the scene file (JSON)")->required();
    submit_command->add_option("--camera", submit.camera, "a camera preset of the scene");
    submit_command->add_option("--window", submit.window, "make every window WxH pixels");
    submit_command->add_option("--codec", submit.color_codec,
                               "codec of output frames' color: raw, rle, lz4, zstd:L, jpeg:Q");
    submit_command->add_option("--depth-codec", submit.depth_codec,
                               "codec of their depth: raw, depth24+lz4, depth16+zstd:3, ...");
    submit_command->add_option("--latency", submit.latency,
                               "frames under way at once beyond the current one (config latency)");
    submit_command->add_flag("--continuous", submit.continuous,
                             "render frame after frame instead of on demand");
    submit_command->add_flag("--share-pipes", submit.share_pipes,
                             "let sessions that share theirs take turns on its pipes, and take "
                             "turns on theirs where free pipes are too few");
    submit_command
        ->add_option("--on-lost-agent", submit.on_lost_agent,
                     "when an agent of the session is lost: place the session again on free "
                     "pipes (replace, the default), go on without the agent's nodes "
                     "(degrade, also where replace finds no free pipe) or fail it")
        ->transform(CLI::CheckedTransformer(
            std::map<std::string, std::string>{{"replace", "LOST_AGENT_POLICY_REPLACE"},
                                               {"degrade", "LOST_AGENT_POLICY_DEGRADE"},
                                               {"fail", "LOST_AGENT_POLICY_FAIL"}}));
    submit_command->add_option("--orbit", submit.orbit_degrees,
                               "continuous: degrees the camera orbits per frame");
    submit_command
        ->add_option("--interactive", submit.interactive,
                     "while the camera moves, draw at RESOLUTION_SCALE,LOD[,SAMPLE_DISTANCE_SCALE] "
                     "(such as 0.5,0.1,2); a full-quality still follows once it rests")
        ->delimiter(',');
    submit_command->add_option("--timeout-ms", submit.timeout_ms, "how long to wait for the reply")
        ->check(CLI::PositiveNumber);

    tessera::cli::FrameOptions frame;
    auto* frame_command =
        app.add_subcommand("frame", "write a session's latest frame (PNG, or JPEG for .jpg)");
    frame_command->add_option("SESSION", frame.session, "the session id")->required();
    frame_command->add_option("-o,--out", frame.out, "the file to write: .png, or .jpg for JPEG")
        ->required();
    frame_command->add_option("--after", frame.after, "wait for a frame newer than this one");
    frame_command->add_option("--destination", frame.destination, "the destination's index");
    frame_command->add_option("--timeout-ms", frame.timeout_ms, "how long to wait for the frame")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();

    tessera::cli::SessionsOptions sessions;
    auto* sessions_command = app.add_subcommand("sessions", "list a server's sessions");
    sessions_command->add_flag("--json", sessions.json, "print them as JSON");

    tessera::cli::SessionsOptions close;
    auto* close_command = app.add_subcommand("close", "close a session and free its pipes");
    close_command->add_option("SESSION", close.session, "the session id")->required();

    tessera::cli::ReserveOptions reserve;
    auto* reserve_command =
        app.add_subcommand("reserve", "reserve pipes for a time; prints the reservation's id");
    auto* count = reserve_command->add_option("--pipes", reserve.pipes, "this many pipes, any");
    reserve_command->add_option("--pipe", reserve.pipe_ids, "this pipe, NODE_NAME/INDEX (repeat)")
        ->excludes(count);
    reserve_command->add_option("--start", reserve.start, "from this time (RFC 3339); unset: now");
    reserve_command->add_option("--minutes", reserve.minutes, "for this long")
        ->capture_default_str();
    reserve_command
        ->add_option("--lend", reserve.lend,
                     "the pipes your sessions leave idle: kept (none), lent until a session of "
                     "yours needs them (until_needed), lent for the window (never_mind)")
        ->check(CLI::IsMember(tessera::cli::lend_names()))
        ->capture_default_str();

    tessera::cli::ViewOptions view;
    auto* view_command = app.add_subcommand("view", "show a session's frames in a window");
    view_command->add_option("SESSION_URL", view.url, "http://HOST:PORT/v1/sessions/ID")
        ->required();
    view_command->add_option("--frames", view.frames, "end once this many frames were shown")
        ->check(CLI::PositiveNumber);
    view_command->add_option("--screenshot", view.screenshot,
                             "at the end, write the window's last frame to this PNG file");
    view_command->add_option("--still", view.still,
                             "the format of frames at rest: png or jpeg:Q (the server's default)");
    view_command->add_option("--interactive", view.interactive,
                             "the format while the camera moves, e.g. jpeg:60/2 (Q/scale)");
    view_command->add_option("--timeout-ms", view.timeout_ms, "how long connecting may take")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();

    // The server and the bearer token of every command that speaks the
    // HTTP API.
    for (auto [command, server] :
         {std::pair{status_command, &status.server}, std::pair{submit_command, &submit.server},
          std::pair{frame_command, &frame.server}, std::pair{sessions_command, &sessions.server},
          std::pair{close_command, &close.server}, std::pair{reserve_command, &reserve.server}}) {
        command->add_option("--url", server->url, "the server's HTTP API, http://HOST:PORT")
            ->envname("TESSERA_URL")
            ->capture_default_str();
        command
            ->add_option("--api-key", server->api_key,
                         "an application's API key, or the admin token")
            ->envname("TESSERA_API_KEY");
    }
    view_command
        ->add_option("--api-key", view.api_key, "an application's API key, or the admin token")
        ->envname("TESSERA_API_KEY");

    CLI11_PARSE(app, argc, argv);

    spdlog::set_default_logger(spdlog::stderr_color_mt("tessera"));
    spdlog::set_level(spdlog::level::from_str(log_level));
    if (*status_command) return tessera::cli::run_status(status, std::cout, std::cerr);
    if (*submit_command) return tessera::cli::run_submit(submit, std::cout, std::cerr);
    if (*frame_command) return tessera::cli::run_frame(frame, std::cout, std::cerr);
    if (*sessions_command) return tessera::cli::run_sessions(sessions, std::cout, std::cerr);
    if (*close_command) return tessera::cli::run_close(close, std::cout, std::cerr);
    if (*reserve_command) return tessera::cli::run_reserve(reserve, std::cout, std::cerr);
    if (*view_command) return tessera::cli::run_view(view, std::cout, std::cerr);
    if (!window.empty()) plan.window = tessera::cli::parse_window_size(window);
    return tessera::cli::run_plan(plan, std::cout, std::cerr);
}
