#include "status_command.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <exception>
#include <ostream>

#include "tessera/server/status_client.hpp"

namespace tessera::cli {
namespace {

std::string state_name(tessera::v1::AgentState state) {
    switch (state) {
        case tessera::v1::AGENT_STATE_ALIVE:
            return "alive";
        case tessera::v1::AGENT_STATE_LOST:
            return "lost";
        default:
            return "unknown";
    }
}

std::string backend_name(tessera::v1::PipeBackend backend) {
    switch (backend) {
        case tessera::v1::PIPE_BACKEND_EGL:
            return "egl";
        case tessera::v1::PIPE_BACKEND_OSMESA:
            return "osmesa";
        case tessera::v1::PIPE_BACKEND_GLFW:
            return "glfw";
        default:
            return "unspecified";
    }
}

}  // namespace

int run_status(const StatusOptions& options, std::ostream& out, std::ostream& err) {
    tessera::v1::StatusReply reply;
    try {
        reply = tessera::server::query_status(options.server,
                                              std::chrono::milliseconds(options.timeout_ms));
    } catch (const std::exception& e) {
        err << e.what() << "\n";
        return 1;
    }
    if (options.json) {
        std::string json;
        google::protobuf::util::JsonPrintOptions print;
        print.always_print_primitive_fields = true;
        const auto status = google::protobuf::util::MessageToJsonString(reply, &json, print);
        if (!status.ok()) {
            err << "status: cannot print the reply as JSON: " << status.ToString() << "\n";
            return 1;
        }
        out << json << "\n";
        return 0;
    }
    out << fmt::format("{} agent(s) at {}\n", reply.agents_size(), options.server);
    for (const auto& agent : reply.agents()) {
        out << fmt::format("{:<16} {:<10} host {:<20} {:<6} last seen {} ms ago\n", agent.name(),
                           agent.agent_id(), agent.host(), state_name(agent.state()),
                           agent.last_seen_ms_ago());
        for (const auto& pipe : agent.pipes()) {
            const auto& capability = pipe.capability();
            out << fmt::format(
                "  pipe {} {} {} MiB {}{}\n", capability.index(),
                backend_name(capability.backend()), capability.memory_bytes() >> 20,
                pipe.holder().empty() ? "free" : "held by " + pipe.holder(),
                capability.gl_renderer().empty()
                    ? std::string()
                    : fmt::format(" ({}, {})", capability.gl_renderer(), capability.gl_version()));
        }
    }
    return 0;
}

}  // namespace tessera::cli
