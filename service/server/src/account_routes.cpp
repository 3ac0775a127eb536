// The Applications, Reservations and Nodes services: what the admin makes
// and lists, what an application reserves, the pipes a caller may see.
#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "routes_impl.hpp"
#include "tessera/server/api_error.hpp"
#include "tessera/server/key_table.hpp"
#include "tessera/server/protocol.hpp"

namespace tessera::server {
namespace fs = std::filesystem;
using json = nlohmann::json;

std::string backend_name(v1::PipeBackend backend) {
    std::string name = v1::PipeBackend_Name(backend);
    const std::string prefix = "PIPE_BACKEND_";
    if (name.rfind(prefix, 0) == 0) name = name.substr(prefix.size());
    for (auto& c : name) c = char(std::tolower(static_cast<unsigned char>(c)));
    return name;
}

v1::Application Routes::Impl::create_application(const Bearer& caller,
                                                 const v1::CreateApplicationRequest& r) const {
    return call(caller, [&](v1::AgentMessage& m) { *m.mutable_create_application() = r; })
        .application();
}

v1::ListApplicationsResponse Routes::Impl::list_applications(
    const Bearer& caller, const v1::ListApplicationsRequest&) const {
    return call(caller, [](v1::AgentMessage& m) { m.mutable_list_applications(); }).applications();
}

v1::Reservation Routes::Impl::create_reservation(const Bearer& caller,
                                                 const v1::CreateReservationRequest& r) const {
    return call(caller, [&](v1::AgentMessage& m) { *m.mutable_create_reservation() = r; })
        .reservation();
}

v1::ListReservationsResponse Routes::Impl::list_reservations(
    const Bearer& caller, const v1::ListReservationsRequest&) const {
    return call(caller, [](v1::AgentMessage& m) { m.mutable_list_reservations(); }).reservations();
}

v1::Reservation Routes::Impl::delete_reservation(const Bearer& caller,
                                                 const v1::DeleteReservationRequest& r) const {
    return call(caller, [&](v1::AgentMessage& m) { *m.mutable_delete_reservation() = r; })
        .reservation();
}

v1::ListNodesResponse Routes::Impl::list_nodes(const Bearer& caller,
                                               const v1::ListNodesRequest&) const {
    const auto reply = call(caller, [](v1::AgentMessage& m) { m.mutable_status_request(); });
    v1::ListNodesResponse out;
    for (const auto& agent : reply.status_reply().agents()) {
        auto* node = out.add_nodes();
        node->set_id(agent.agent_id());
        node->set_name(agent.name());
        node->set_host(agent.host());
        node->set_state(agent.state() == v1::AGENT_STATE_ALIVE ? "alive" : "lost");
        node->set_last_seen_ms_ago(agent.last_seen_ms_ago());
        for (const auto& pipe : agent.pipes()) {
            auto* p = node->add_pipes();
            p->set_index(pipe.capability().index());
            p->set_backend(backend_name(pipe.capability().backend()));
            p->set_gl_renderer(pipe.capability().gl_renderer());
            p->set_state(pipe.busy() ? "busy" : "free");
            p->set_holder(pipe.holder());
            *p->mutable_sharers() = pipe.sharers();
        }
    }
    return out;
}

}  // namespace tessera::server
