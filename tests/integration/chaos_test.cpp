// Chaos (label chaos): three applications' sessions on one server while
// their agents are killed (SIGKILL) or frozen past the heartbeat timeout
// and thawed (SIGSTOP, SIGCONT: to the server a link cut and restored), one
// fault a round, the victim and the fault drawn from a seeded generator;
// in one round, drawn too, the server itself is killed (SIGKILL) and
// started again on its state store. After every fault: no session failed,
// since free pipes were always left; every session's next frame is
// bit-equal to its frame before any fault (synthetic backend, a still
// camera: the same decomposition draws the same pixels), so no part is
// missing, doubled or another session's, and its number is past every
// frame shown before; nothing accepted is lost; the server's memory stays
// flat between restarts.
//
// TESSERA_CHAOS_SEED=N replays a run; the seed is printed either way.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "process.hpp"
#include "session_client.hpp"
#include "tessera/v1/service.pb.h"
#include "test_server.hpp"

namespace tessera::integration {
namespace {

namespace fs = std::filesystem;
namespace v1 = tessera::v1;
using json = nlohmann::json;
using std::chrono::milliseconds;

// As in the recovery tests: agents starved of the CPU on a loaded 2-core
// machine are not lost by accident, and a freeze of twice this is.
constexpr milliseconds heartbeat_timeout{1500};
constexpr int rounds = 7;

std::uint32_t chaos_seed() {
    if (const char* given = std::getenv("TESSERA_CHAOS_SEED"))
        return std::uint32_t(std::stoul(given));
    return 20261224;
}

// One application's session: its key, id and the frame it drew before
// any fault.
struct Tenant {
    std::string application, key, config;
    int width = 0, height = 0;
    std::string id;
    Pixels reference;
    int frames = 0;  // the last frame number fetched
};

class Chaos : public ::testing::Test {
protected:
    Chaos() : folder_(test_folder()), workers_(free_port()) { start_server(); }

    // On the same agents' port and state store as any server before it.
    void start_server() {
        server_.reset();
        server_ = std::make_unique<TestServer>(
            folder_,
            with_tokens({"--workers", "tcp://127.0.0.1:" + std::to_string(workers_), "--data",
                         (folder_ / "data").string(), "--heartbeat-interval-ms", "250",
                         "--heartbeat-timeout-ms", std::to_string(heartbeat_timeout.count())}),
            "server-" + std::to_string(++starts_));
    }

    TestServer& server() { return *server_; }

    void join_agent() {
        const std::string name = "agent-" + std::to_string(++joined_);
        agents_[name] = join(server(), folder_, name);
    }

    std::string create_application(const std::string& name) {
        server::HttpClient admin("127.0.0.1", server().port(), milliseconds(10000));
        admin.set_bearer(admin_token);
        const auto created = admin.send("POST", "/v1/applications", json{{"name", name}}.dump());
        EXPECT_EQ(created.status, 201) << created.body;
        return json::parse(created.body).value("api_key", "");
    }

    // The tenant's next frame as its application fetches it.
    Pixels next_frame(Tenant& t, const std::string& tag) {
        if (t.frames >= 0) {
            server::HttpClient client("127.0.0.1", server().port(), milliseconds(10000));
            client.set_bearer(t.key);
            const auto asked =
                client.send("POST", "/v1/sessions/" + t.id + "/frames", R"({"count":1})");
            EXPECT_LT(asked.status, 300) << asked.body;
        }
        const auto file = folder_ / (tag + ".png");
        std::vector<std::string> words{"frame", t.id, "-o", file.string(), "--timeout-ms", "30000"};
        if (t.frames >= 0) words.insert(words.end(), {"--after", std::to_string(t.frames)});
        EXPECT_EQ(run(tessera_command(server(), words, t.key), folder_, tag), 0)
            << read_text(folder_ / (tag + ".err")) << server().log();
        const std::string said = read_text(folder_ / (tag + ".out"));
        // "frame N -> FILE"
        if (said.rfind("frame ", 0) == 0) t.frames = std::stoi(said.substr(6));
        return read_png(file);
    }

    // The agents that hold a pipe of some session, by name.
    std::vector<std::string> holders() {
        std::vector<std::string> out;
        const auto listed = api<v1::ListNodesResponse>(server(), "GET", "/v1/nodes");
        for (const auto& node : listed.nodes()) {
            if (node.state() != "alive" || !agents_.count(node.name())) continue;
            for (const auto& pipe : node.pipes()) {
                if (!pipe.holder().empty()) {
                    out.push_back(node.name());
                    break;
                }
            }
        }
        // Registration order varies from run to run; names do not.
        std::sort(out.begin(), out.end());
        return out;
    }

    // Agents lost, over the sessions' events.
    int losses() {
        int n = 0;
        for (const auto& t : tenants_) {
            const auto info = session_info(server(), t.id).session;
            for (const auto& event : info.events()) {
                n += event.kind() == v1::SESSION_EVENT_KIND_AGENT_LOST;
            }
        }
        return n;
    }

    // Every session running, its next frame bit-equal to its first and
    // numbered past every frame fetched before.
    void check_frames(int round) {
        for (auto& t : tenants_) {
            const auto info = session_info(server(), t.id).session;
            ASSERT_EQ(info.state(), "running") << t.application << ": " << info.error();
            const int before = t.frames;
            const Pixels frame = next_frame(t, t.application + "-round-" + std::to_string(round));
            EXPECT_GT(t.frames, before) << t.application << " round " << round;
            EXPECT_TRUE(frame.rgba == t.reference.rgba)
                << t.application << " round " << round << ": PSNR " << psnr(frame, t.reference)
                << " dB against its frame before the faults";
        }
    }

    bool all_running() {
        for (const auto& t : tenants_) {
            if (session_info(server(), t.id).session.state() != "running") return false;
        }
        return true;
    }

    fs::path folder_;
    int workers_;
    int starts_ = 0;
    std::unique_ptr<TestServer> server_;
    std::map<std::string, std::unique_ptr<Process>> agents_;
    int joined_ = 0;
    std::vector<Tenant> tenants_;
};

TEST_F(Chaos, SessionsOfThreeApplicationsSurviveLostAgentsAndARestartedServerFrameForFrame) {
    const std::uint32_t seed = chaos_seed();
    std::cout << "chaos seed " << seed << " (TESSERA_CHAOS_SEED replays it)" << std::endl;
    std::mt19937 random(seed);

    // 2 + 3 + 1 pipes for the sessions, two free.
    for (int i = 0; i < 8; ++i) join_agent();
    ASSERT_TRUE(wait_until([&] { return alive(server()) == 8; }, startup)) << server().log();
    // Window sizes of their own: a frame of another session cannot pass
    // for one's own.
    for (const auto& [application, config, width, height] :
         {std::tuple{"viz-lab", "2D-2", 640, 512}, std::tuple{"physics", "DB-3-ds", 576, 448},
          std::tuple{"outreach", "1-window", 512, 384}}) {
        Tenant& t = tenants_.emplace_back();
        t.application = application;
        t.config = config;
        t.width = width;
        t.height = height;
        t.key = create_application(t.application);
        server::HttpClient client("127.0.0.1", server().port(), milliseconds(10000));
        client.set_bearer(t.key);
        const auto created = client.send(
            "POST", "/v1/sessions",
            json{
                {"config", t.config}, {"scene", "sphere"}, {"width", t.width}, {"height", t.height}}
                .dump());
        ASSERT_EQ(created.status, 201) << created.body;
        t.id = json::parse(created.body).value("id", "");
        t.frames = -1;
        t.reference = next_frame(t, t.application + "-reference");
        ASSERT_EQ(t.reference.width, t.width) << t.application;
    }
    const int restart_round = 2 + int(random() % (rounds - 1));
    // Losses the sessions' events must show: the agent faults since the
    // server started (a restarted server knows none before it).
    int expected_losses = 0;
    // The server's memory after the first round it served whole.
    std::optional<std::size_t> memory_after_first;

    for (int round = 1; round <= rounds; ++round) {
        if (round == restart_round) {
            std::cout << "round " << round << ": kill the server, start it again" << std::endl;
            server().kill(SIGKILL);
            ASSERT_TRUE(server().wait_for_exit(milliseconds(10000)));
            start_server();
            expected_losses = 0;
            memory_after_first.reset();
            ASSERT_TRUE(
                wait_until([&] { return all_running() && alive(server()) == int(agents_.size()); },
                           milliseconds(60000)))
                << "round " << round << server().log();
            check_frames(round);
            continue;
        }
        const auto candidates = holders();
        ASSERT_FALSE(candidates.empty()) << server().log();
        const std::string victim = candidates[random() % candidates.size()];
        const bool kill = random() % 2 == 0;
        std::cout << "round " << round << ": " << (kill ? "kill " : "freeze ") << victim
                  << std::endl;
        ++expected_losses;
        if (kill) {
            agents_.at(victim)->signal(SIGKILL);
            agents_.erase(victim);
            join_agent();  // a free pipe stays for the next fault
        } else {
            agents_.at(victim)->signal(SIGSTOP);
            std::this_thread::sleep_for(2 * heartbeat_timeout);
            agents_.at(victim)->signal(SIGCONT);
        }
        // The fault hit a session (each round adds a loss, more where a
        // starved agent was lost too), which was placed again and runs;
        // frozen agents are back.
        ASSERT_TRUE(wait_until(
            [&] {
                return losses() >= expected_losses && all_running() &&
                       alive(server()) == int(agents_.size());
            },
            milliseconds(60000)))
            << "round " << round << server().log();
        check_frames(round);
        if (!memory_after_first) memory_after_first = rss_bytes(server().pid());
    }
    const std::size_t memory = rss_bytes(server().pid());
    std::cout << "server memory after its first round: " << memory_after_first.value_or(0)
              << " bytes, at the end: " << memory << std::endl;

    // The server keeps bounded histories (frames, events), and a session
    // placed again lets go of what its stopped render clients held.
    // Measured here over five agent faults after the first, without a
    // restart: +2.8 and +3.9 MB in two runs, and +8.4 MB while the
    // mappings of stopped clients' shared memory were kept; 6 MiB lies
    // between, with room for the allocator's noise on either side.
    if (memory_after_first) {
        EXPECT_LT(memory, *memory_after_first + (std::size_t(6) << 20));
    }

    // Nothing accepted was lost: the applications and their keys stand.
    const auto listed = json::parse([&] {
        server::HttpClient admin("127.0.0.1", server().port(), milliseconds(10000));
        admin.set_bearer(admin_token);
        return admin.send("GET", "/v1/applications").body;
    }());
    EXPECT_EQ(listed["applications"].size(), tenants_.size());
    for (const auto& t : tenants_) {
        server::HttpClient client("127.0.0.1", server().port(), milliseconds(10000));
        client.set_bearer(t.key);
        EXPECT_EQ(client.send("GET", "/v1/sessions/" + t.id).status, 200) << t.application;
    }
}

}  // namespace
}  // namespace tessera::integration
