// What the recovery tests do to a TestServer's sessions around a fault:
// agents joined by hand, which of them holds a session's pipe, a session's
// events, its frames after a given one, and the wait for it to run again.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "process.hpp"
#include "session_client.hpp"
#include "tessera/v1/service.pb.h"
#include "tessera/v1/session.pb.h"
#include "test_server.hpp"

namespace tessera::integration {

// A server's flags that lose an agent within seconds, and not an agent
// starved of the CPU by render clients beside it on a loaded 2-core
// machine.
std::vector<std::string> losing_agents_fast();

// Agents `names`, joined by hand, once all of them are alive beside those
// that were.
std::vector<std::unique_ptr<Process>> agents(const TestServer& server,
                                             const std::filesystem::path& folder,
                                             const std::vector<std::string>& names);

// The name of an agent one of whose pipes `session` holds; empty if none.
std::string holder_of(const TestServer& server, const std::string& session);

std::vector<v1::SessionEventKind> kinds(const v1::Session& session);

// `tessera frame id --after after` into `folder`/NAME.png; what the
// command printed (`frame N -> FILE`).
std::string frame_after(const TestServer& server, const std::filesystem::path& folder,
                        const std::string& id, int after, const std::string& name);

// Frame 1 of an on-demand session `id`, asked for after the fault: the
// frame after the one shown before, numbered so.
Pixels next_frame(const TestServer& server, const std::filesystem::path& folder,
                  const std::string& id);

// Waits until `id` ran again after a fault (or failed); its info then.
v1::Session resumed(const TestServer& server, const std::string& id);

}  // namespace tessera::integration
