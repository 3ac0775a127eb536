// Sessions of the sample configs on made-up agents, and the messages
// their render clients send, for the tests of session.cpp.
#pragma once

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/core/parse.hpp"
#include "tessera/server/session.hpp"

namespace tessera::server::fixture {

inline std::string text_of(const std::string& name) {
    const std::string path = std::string(TESSERA_SOURCE_DIR) + "/configs/" + name;
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

inline Agent agent(const std::string& id, int pipes = 1) {
    Agent a{id, "name-" + id, "host", "conn-" + id, {}, AgentState::alive, TimePoint{}};
    for (int i = 0; i < pipes; ++i)
        a.pipes.emplace_back().capability = PipeCapability{i, "egl", {}, {}, 0};
    return a;
}

inline SessionSetup setup_of(const std::string& config, std::uint32_t latency, bool continuous) {
    SessionSetup setup;
    setup.request.set_config_name(config);
    setup.request.set_config_text(text_of(config));
    setup.request.set_continuous(continuous);
    setup.config = core::parse_config(setup.request.config_text(), config);
    setup.camera = core::Camera{{0, 0, 2}, {0, 0, 0}, {0, 1, 0}};
    setup.latency = latency;
    return setup;
}

inline Session make_session(const std::string& config, std::uint32_t latency, bool continuous,
                            int agents) {
    SessionSetup setup = setup_of(config, latency, continuous);
    std::vector<Agent> inventory;
    for (int i = 0; i < agents; ++i) inventory.push_back(agent("a" + std::to_string(i)));
    return Session("s1", setup, place(setup.config.configs.front(), inventory));
}

inline v1::SessionStarted started_at(const std::string& inbox, const std::string& local_inbox = {},
                                     const std::string& host = {}) {
    v1::SessionStarted started;
    started.set_session_id("s1");
    started.set_inbox_endpoint(inbox);
    started.set_local_inbox_endpoint(local_inbox);
    started.set_host(host);
    return started;
}

inline void start_all(Session& session) {
    for (const auto& id : session.agents()) session.started(id, started_at("tcp://inbox-" + id));
}

inline v1::FrameReport report_of(std::uint64_t frame, const std::string& agent) {
    v1::FrameReport r;
    r.set_session_id("s1");
    r.set_frame(frame);
    r.set_client("name-" + agent);
    return r;
}

inline transport::FrameMessage final_of(std::uint64_t frame, int w, int h) {
    transport::FrameMessage m;
    m.header.set_session_id("s1");
    m.header.set_frame_number(frame);
    m.header.mutable_viewport()->set_w(w);
    m.header.mutable_viewport()->set_h(h);
    return m;
}

inline v1::FinalImage final_header(std::uint64_t frame, int destination) {
    v1::FinalImage h;
    h.set_destination(destination);
    h.set_eye(v1::EYE_CYCLOP);
    h.mutable_frame()->set_frame_number(frame);
    return h;
}

}  // namespace tessera::server::fixture
