#include "recovery_client.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

namespace tessera::integration {

namespace fs = std::filesystem;
namespace v1 = tessera::v1;
using std::chrono::milliseconds;
using ::testing::HasSubstr;

std::vector<std::string> losing_agents_fast() {
    return with_tokens({"--heartbeat-interval-ms", "250", "--heartbeat-timeout-ms", "1500"});
}

std::vector<std::unique_ptr<Process>> agents(const TestServer& server, const fs::path& folder,
                                             const std::vector<std::string>& names) {
    const int before = alive(server);
    std::vector<std::unique_ptr<Process>> started;
    for (const auto& name : names) started.push_back(join(server, folder, name));
    EXPECT_TRUE(wait_until([&] { return alive(server) == before + int(names.size()); }, startup))
        << server.log();
    return started;
}

std::string holder_of(const TestServer& server, const std::string& session) {
    const auto listed = api<v1::ListNodesResponse>(server, "GET", "/v1/nodes");
    for (const auto& node : listed.nodes()) {
        for (const auto& pipe : node.pipes()) {
            if (pipe.holder() == session) return node.name();
        }
    }
    return {};
}

std::vector<v1::SessionEventKind> kinds(const v1::Session& session) {
    std::vector<v1::SessionEventKind> out;
    for (const auto& event : session.events()) out.push_back(event.kind());
    return out;
}

std::string frame_after(const TestServer& server, const fs::path& folder, const std::string& id,
                        int after, const std::string& name) {
    EXPECT_EQ(run(tessera_command(server, {"frame", id, "-o", (folder / (name + ".png")).string(),
                                           "--after", std::to_string(after)}),
                  folder, name),
              0)
        << read_text(folder / (name + ".err")) << server.log();
    return read_text(folder / (name + ".out"));
}

Pixels next_frame(const TestServer& server, const fs::path& folder, const std::string& id) {
    render_one_more(server, id);
    EXPECT_THAT(frame_after(server, folder, id, 0, "after"), HasSubstr("frame 1 "));
    return read_png(folder / "after.png");
}

v1::Session resumed(const TestServer& server, const std::string& id) {
    EXPECT_TRUE(wait_until(
        [&] {
            const auto now = session_info(server, id).session;
            const auto ks = kinds(now);
            return now.state() == "failed" ||
                   std::count(ks.begin(), ks.end(), v1::SESSION_EVENT_KIND_RESUMED) == 1;
        },
        milliseconds(60000)))
        << server.log();
    return session_info(server, id).session;
}

}  // namespace tessera::integration
