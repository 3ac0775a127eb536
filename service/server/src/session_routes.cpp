// The Sessions service: sessions opened from a sample config and scene or
// from their text, listed, closed, rendered on demand, their cameras moved
// and their statistics read; and the samples one may open.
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

v1::Session to_api(const v1::SessionInfo& info) {
    v1::Session out;
    out.set_id(info.session_id());
    out.set_state(state_name(info.state()));
    out.set_error(info.error());
    out.set_frames_done(info.frames_done());
    out.set_latency(info.latency());
    for (const auto& agent : info.agents()) out.add_nodes(agent);
    out.set_frames_per_second(info.frames_per_second());
    out.set_application(info.application());
    out.set_reservation(info.reservation());
    out.set_config(info.config_name());
    out.set_share_pipes(info.share_pipes());
    out.set_on_lost_agent(info.on_lost_agent());
    *out.mutable_events() = info.events();
    out.set_config_text(info.config_text());
    if (info.has_until()) *out.mutable_until() = info.until();
    out.set_borrowed_from(info.borrowed_from());
    return out;
}

namespace {

// The one session a reply to a change of it (close, render) carries.
v1::Session changed_session(const v1::AgentMessage& reply, const char* what) {
    const auto& list = reply.sessions_reply().sessions();
    if (list.empty()) {
        throw ApiError(ApiCode::internal, std::string(what) + ": no session in the reply");
    }
    return to_api(list[0]);
}

}  // namespace

std::string read_file(const fs::path& file, const std::string& field) {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        throw ApiError(ApiCode::internal, fmt::format("{}: cannot read {}", field, file.string()));
    }
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

fs::path sample(const fs::path& folder, std::string name, const std::string& extension,
                const std::string& field, const char* kind) {
    if (name.size() > extension.size() &&
        name.compare(name.size() - extension.size(), extension.size(), extension) == 0) {
        name.resize(name.size() - extension.size());
    }
    static const std::regex plain(R"([A-Za-z0-9][A-Za-z0-9_.-]*)");
    if (!std::regex_match(name, plain) || name.find("..") != std::string::npos) {
        throw ApiError(
            ApiCode::invalid_argument,
            fmt::format("{} \"{}\": expected the name of a sample {}", field, name, kind), field);
    }
    const fs::path file = folder / (name + extension);
    if (!fs::is_regular_file(file)) {
        throw ApiError(ApiCode::invalid_argument,
                       fmt::format("{} \"{}\": no sample {} {} in {}", field, name, kind,
                                   name + extension, folder.string()),
                       field);
    }
    return file;
}

std::vector<v1::SessionInfo> Routes::Impl::sessions(const Bearer& caller, bool history) const {
    const auto reply = call(
        caller, [&](v1::AgentMessage& m) { m.mutable_sessions_request()->set_history(history); });
    const auto& list = reply.sessions_reply().sessions();
    return {list.begin(), list.end()};
}

v1::SessionInfo Routes::Impl::session(const Bearer& caller, const std::string& id,
                                      bool history) const {
    for (auto& info : sessions(caller, history)) {
        if (info.session_id() == id) return info;
    }
    throw ApiError(ApiCode::not_found, fmt::format("no session '{}'", id), "id");
}

v1::ListSamplesResponse Routes::Impl::list_samples(const Bearer& caller,
                                                   const v1::ListSamplesRequest&) const {
    // The control loop judges the key, as for every other method.
    (void)call(caller, [](v1::AgentMessage& m) { m.mutable_status_request(); });
    v1::ListSamplesResponse out;
    auto names = [](const fs::path& folder, const std::string& extension) {
        std::vector<std::string> found;
        std::error_code ec;
        for (const auto& entry : fs::directory_iterator(folder, ec)) {
            if (entry.is_regular_file() && entry.path().extension() == extension) {
                found.push_back(entry.path().stem().string());
            }
        }
        std::sort(found.begin(), found.end());
        return found;
    };
    for (const auto& name : names(options.configs, ".eqc")) out.add_configs(name);
    for (const auto& name : names(options.configs / "scenes", ".json")) out.add_scenes(name);
    return out;
}

v1::Session Routes::Impl::create_session(const Bearer& caller,
                                         const v1::CreateSessionRequest& r) const {
    v1::AgentMessage message;
    auto* open = message.mutable_open_session();
    if (r.config().empty() == r.config_text().empty()) {
        throw ApiError(ApiCode::invalid_argument,
                       "config, config_text: expected exactly one of the two", "config");
    }
    if (r.scene().empty() == r.scene_inline().empty()) {
        throw ApiError(ApiCode::invalid_argument,
                       "scene, scene_inline: expected exactly one of the two", "scene");
    }
    const fs::path scenes = options.configs / "scenes";
    if (!r.config().empty()) {
        const auto file = sample(options.configs, r.config(), ".eqc", "config", "config");
        open->set_config_name(file.filename().string());
        open->set_config_text(read_file(file, "config"));
    } else {
        open->set_config_name("config_text");
        open->set_config_text(r.config_text());
    }
    if (!r.scene().empty()) {
        const auto file = sample(scenes, r.scene(), ".json", "scene", "scene");
        open->set_scene_name(file.filename().string());
        open->set_scene_json(read_file(file, "scene"));
    } else {
        open->set_scene_name("scene_inline");
        open->set_scene_json(r.scene_inline());
    }
    // Inline scenes' relative data paths resolve where the samples' do.
    open->set_scene_directory(scenes.string());
    open->set_camera_preset(r.camera());
    open->set_width(r.width());
    open->set_height(r.height());
    open->set_color_codec(r.codec());
    open->set_depth_codec(r.depth_codec());
    open->set_orbit_degrees_per_frame(r.orbit_degrees_per_frame());
    if (r.has_interactive()) *open->mutable_interactive() = r.interactive();
    if (r.has_latency()) open->set_latency(r.latency());
    open->set_continuous(r.continuous());
    open->set_share_pipes(r.share_pipes());
    open->set_on_lost_agent(r.on_lost_agent());
    open->set_reservation(r.reservation());
    open->set_wait(r.wait());
    if (r.has_require_until_after()) *open->mutable_require_until_after() = r.require_until_after();
    const auto reply = call(caller, [&](v1::AgentMessage& m) { m = std::move(message); });
    return to_api(session(caller, reply.session_opened().session_id(), false));
}

v1::ListSessionsResponse Routes::Impl::list_sessions(const Bearer& caller,
                                                     const v1::ListSessionsRequest&) const {
    v1::ListSessionsResponse out;
    for (const auto& info : sessions(caller, false)) *out.add_sessions() = to_api(info);
    return out;
}

v1::Session Routes::Impl::get_session(const Bearer& caller, const v1::GetSessionRequest& r) const {
    return to_api(session(caller, r.id(), false));
}

v1::Session Routes::Impl::delete_session(const Bearer& caller,
                                         const v1::DeleteSessionRequest& r) const {
    const auto reply = call(
        caller, [&](v1::AgentMessage& m) { m.mutable_close_session()->set_session_id(r.id()); });
    return changed_session(reply, "close");
}

v1::Session Routes::Impl::render_frames(const Bearer& caller,
                                        const v1::RenderFramesRequest& r) const {
    // Frames are worth asking for one at a time or a few; a bound keeps
    // one request from keeping pipes busy for hours.
    constexpr std::uint32_t max_count = 1000;
    if (r.count() == 0 || r.count() > max_count) {
        throw ApiError(ApiCode::invalid_argument,
                       fmt::format("count {}: expected 1 to {}", r.count(), max_count), "count");
    }
    const auto reply = call(caller, [&](v1::AgentMessage& m) {
        m.mutable_render_frames()->set_session_id(r.id());
        m.mutable_render_frames()->set_count(r.count());
    });
    return changed_session(reply, "render");
}

v1::SetCameraResponse Routes::Impl::set_camera(const Bearer& caller,
                                               const v1::SetCameraRequest& r) const {
    const auto reply = call(caller, [&](v1::AgentMessage& m) {
        auto* set = m.mutable_set_camera();
        set->set_session_id(r.id());
        if (r.has_position()) *set->mutable_position() = r.position();
        if (r.has_focal_point()) *set->mutable_focal_point() = r.focal_point();
        if (r.has_view_up()) *set->mutable_view_up() = r.view_up();
        set->set_azimuth(r.azimuth());
        set->set_elevation(r.elevation());
        if (r.has_zoom()) set->set_zoom(r.zoom());
    });
    const auto& set = reply.camera_set();
    v1::SetCameraResponse out;
    out.set_id(set.session_id());
    *out.mutable_camera() = set.camera();
    out.set_frame(set.frame());
    return out;
}

v1::SessionStats Routes::Impl::get_stats(const Bearer& caller, const v1::GetStatsRequest& r) const {
    const auto info = session(caller, r.id(), true);
    v1::SessionStats out;
    out.set_id(info.session_id());
    out.set_frames_done(info.frames_done());
    out.set_frames_per_second(info.frames_per_second());
    for (const auto& frame : info.history()) *out.add_frames() = frame;
    return out;
}

}  // namespace tessera::server
