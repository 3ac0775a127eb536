// The server's resource inventory: the worker agents that registered, their
// pipes, and whether each pipe is free or held. Pure state driven by the
// agents' messages and by time points the caller passes in (no clock is
// read here), so that every rule below is tested without real time.
//
// Rules:
// - A registration names the agent (unique), its host and its pipes. A name
//   that is alive on another connection is refused: two processes claiming
//   one name is a deployment mistake, and rebinding would silently take the
//   pipes a session holds on the first one. A name that is lost, or alive on
//   the same connection (a register sent again), is rebound to the new
//   registration; its pipes start free, since the process behind the new
//   registration runs none of the old render clients.
// - An agent is lost when no message came from it for `timeout`; a lost
//   agent stays listed as lost until it registers again.
// - Leave removes the agent.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tessera::server {

using Clock = std::chrono::steady_clock;
using TimePoint = Clock::time_point;

struct PipeCapability {
    int index = 0;
    std::string backend;  // "egl", "osmesa", "glfw"
    std::string gl_version;
    std::string gl_renderer;
    std::uint64_t memory_bytes = 0;
    friend bool operator==(const PipeCapability&, const PipeCapability&) = default;
};

struct PipeSlot {
    PipeCapability capability;
    std::string holder;  // empty: free
    // Held by sessions that share their pipes: `holder` and these take
    // turns (see pipe_turns.hpp).
    bool shared = false;
    std::vector<std::string> sharers;
};

enum class AgentState : std::uint8_t { alive, lost };

struct Agent {
    std::string id;
    std::string name;
    std::string host;
    std::string connection;  // the transport's identity of the agent's socket
    std::vector<PipeSlot> pipes;
    AgentState state = AgentState::alive;
    TimePoint last_seen;
};

struct Registration {
    std::string name;
    std::string host;
    std::vector<PipeCapability> pipes;
};

enum class Refusal : std::uint8_t { invalid_registration, name_taken, unknown_agent, pipe_taken };

// What a message did: accepted (with the agent id) or refused, and why.
struct Outcome {
    std::optional<Refusal> refusal;  // unset: accepted
    std::string agent_id;
    std::string message;  // what happened, for the log, or why it was refused
    bool accepted() const { return !refusal; }
};

// Limits a registration must respect; they keep one agent from filling the
// server's memory or its status replies.
inline constexpr std::size_t max_name_length = 64;
inline constexpr std::size_t max_pipes = 64;

class Inventory {
public:
    explicit Inventory(std::chrono::milliseconds timeout);

    Outcome register_agent(const Registration& registration, std::string_view connection,
                           TimePoint now);
    // A heartbeat from the connection the agent registered on; anything
    // else is refused as unknown (after a server restart ids are reissued).
    Outcome heartbeat(std::string_view agent_id, std::string_view connection, TimePoint now);
    Outcome leave(std::string_view agent_id, std::string_view connection);

    // Marks as lost every alive agent silent for longer than the timeout;
    // returns the agents it marked, for the log.
    std::vector<Agent> expire(TimePoint now);

    // Holds a free pipe of an alive agent for `holder` (a session); with
    // `share`, also a pipe held by sessions that share it.
    Outcome hold(std::string_view agent_id, int pipe_index, std::string_view holder,
                 bool share = false);
    // Frees every pipe `holder` held; returns how many. A shared pipe's
    // first sharer becomes its holder.
    int release(std::string_view holder);

    const std::vector<Agent>& agents() const { return agents_; }
    const Agent* find(std::string_view agent_id) const;
    std::chrono::milliseconds timeout() const { return timeout_; }

private:
    Agent* find_mutable(std::string_view agent_id);

    std::chrono::milliseconds timeout_;
    std::vector<Agent> agents_;  // in registration order
    std::uint64_t next_id_ = 1;
};

// The fault of a registration, or nullopt when it is valid.
std::optional<std::string> registration_error(const Registration& registration);

}  // namespace tessera::server
