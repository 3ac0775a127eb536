// The agent protocol's messages as bytes and as inventory values: decoding
// what came off the socket (with its faults as text for the log), and the
// conversions between the wire form and the inventory's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "tessera/server/inventory.hpp"
#include "tessera/v1/agent.pb.h"

namespace tessera::server {

// The version this build speaks: the highest the protocol defines.
inline constexpr std::uint32_t protocol_version = tessera::v1::AgentProtocolVersion_MAX;

// A message, or why the bytes are none: too many of them, not protobuf, or
// no body. The version is not checked here, since a message of another
// version is answered (refused), not dropped.
std::variant<tessera::v1::AgentMessage, std::string> decode(std::string_view bytes,
                                                            std::size_t max_bytes);

std::string encode(const tessera::v1::AgentMessage& message);

// A message of this build's version.
tessera::v1::AgentMessage envelope();

// The fault of a message's version, or empty when this build speaks it.
std::string version_error(const tessera::v1::AgentMessage& message);

Registration to_registration(const tessera::v1::Register& message);

tessera::v1::StatusReply to_status(const std::vector<Agent>& agents, TimePoint now);

// A session state's name as the CLI and the HTTP API show it: "starting",
// "running", "failed", "closed" ("unspecified" otherwise).
std::string state_name(tessera::v1::SessionState state);

// A short printable view of bytes that came off the wire, for the log.
std::string preview(std::string_view bytes, std::size_t max_shown = 32);

}  // namespace tessera::server
