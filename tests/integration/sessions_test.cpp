// Sessions end to end: a real tessera-server with real agents renders every
// sample config distributed, and the final image equals what one process
// renders in place; a lost agent fails its session while others go on; bad
// input to the server or to a render client is refused and logged.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <cmath>
#include <functional>
#include <memory>
#include <regex>
#include <thread>
#include <zmq.hpp>

#include "process.hpp"
#include "tessera/server/control_client.hpp"
#include "tessera/server/protocol.hpp"
#include "tessera/server/status_client.hpp"
#include "tessera/v1/agent.pb.h"
#include "tessera/v1/frame_transfer.pb.h"
#include "tessera/v1/session.pb.h"
// After the protobuf headers: OpenImageIO's byte-swap macros hide the
// functions protobuf's port.h calls.
#include <OpenImageIO/imageio.h>

namespace tessera::integration {
namespace {

namespace fs = std::filesystem;
namespace v1 = tessera::v1;
using std::chrono::milliseconds;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string bin = TESSERA_BIN_DIR;
const fs::path source = TESSERA_SOURCE_DIR;

// Starting a worker (VTK, a GL context probe) takes seconds on a loaded
// 2-core machine; 60 s bounds waits that normally end within 5.
constexpr milliseconds startup{60000};

struct Server {
    std::unique_ptr<Process> process;
    std::string endpoint;
    fs::path log;
};

Server start_server(const fs::path& folder, std::vector<std::string> flags) {
    Server server;
    server.log = folder / "server.err";
    const auto out = folder / "server.out";
    std::vector<std::string> argv{bin + "/tessera-server", "--workers", "tcp://127.0.0.1:0"};
    argv.insert(argv.end(), flags.begin(), flags.end());
    server.process = std::make_unique<Process>(argv, out, server.log);
    EXPECT_TRUE(wait_until([&] { return read_text(out).find('\n') != std::string::npos; },
                           milliseconds(10000)))
        << read_text(server.log);
    const std::string line = read_text(out).substr(0, read_text(out).find('\n'));
    server.endpoint = line.substr(line.find("tcp://"));
    return server;
}

int alive(const std::string& endpoint) {
    int count = 0;
    const auto reply = tessera::server::query_status(endpoint, milliseconds(3000));
    for (const auto& agent : reply.agents()) {
        count += agent.state() == v1::AGENT_STATE_ALIVE;
    }
    return count;
}

// The exit code of a command, or -1 when it did not exit by itself.
int run(const std::vector<std::string>& argv, const fs::path& folder, const std::string& tag) {
    Process process(argv, folder / (tag + ".out"), folder / (tag + ".err"));
    const auto status = process.wait_for_exit(milliseconds(120000));
    return status && WIFEXITED(*status) ? WEXITSTATUS(*status) : -1;
}

struct Pixels {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;
};

Pixels read_png(const fs::path& file) {
    Pixels p;
    auto in = OIIO::ImageInput::open(file.string());
    if (!in) return p;
    const auto& spec = in->spec();
    p.width = spec.width;
    p.height = spec.height;
    p.rgba.resize(std::size_t(p.width) * std::size_t(p.height) * 4);
    in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, p.rgba.data());
    return p;
}

double psnr(const Pixels& a, const Pixels& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) {
        if (i % 4 == 3) continue;
        const double d = double(a.rgba[i]) - double(b.rgba[i]);
        sum += d * d;
    }
    const double mse = sum / double(a.rgba.size() / 4 * 3);
    return mse == 0 ? INFINITY : 10 * std::log10(255.0 * 255.0 / mse);
}

std::string submit(const Server& server, const fs::path& folder, const std::string& config,
                   const std::string& scene, std::vector<std::string> flags = {}) {
    std::vector<std::string> argv{bin + "/tessera",
                                  "submit",
                                  (source / "configs" / config).string(),
                                  "--scene",
                                  (source / "configs/scenes" / scene).string(),
                                  "--server",
                                  server.endpoint,
                                  "--window",
                                  "320x256"};
    argv.insert(argv.end(), flags.begin(), flags.end());
    const std::string tag = "submit-" + fs::path(config).stem().string();
    EXPECT_EQ(run(argv, folder, tag), 0) << read_text(folder / (tag + ".err"));
    const std::string id = read_text(folder / (tag + ".out"));
    return id.substr(0, id.find('\n'));
}

fs::path fetch(const Server& server, const fs::path& folder, const std::string& id,
               const std::string& name) {
    const auto file = folder / (name + ".png");
    EXPECT_EQ(run({bin + "/tessera", "frame", id, "--server", server.endpoint, "-o", file.string()},
                  folder, "frame-" + name),
              0)
        << read_text(folder / ("frame-" + name + ".err")) << read_text(server.log);
    return file;
}

fs::path render_in_place(const fs::path& folder, const std::string& config,
                         const std::string& scene) {
    const auto file = folder / (fs::path(config).stem().string() + "-in-place.png");
    EXPECT_EQ(run({bin + "/tessera-worker", "render", (source / "configs" / config).string(),
                   "--scene", (source / "configs/scenes" / scene).string(), "--window", "320x256",
                   "--out", file.string()},
                  folder, "render"),
              0)
        << read_text(folder / "render.err");
    return file;
}

v1::SessionInfo session_info(const Server& server, const std::string& id) {
    auto message = tessera::server::envelope();
    message.mutable_sessions_request();
    const auto reply =
        tessera::server::request(server.endpoint, message, milliseconds(3000), "sessions");
    for (const auto& s : reply.message.sessions_reply().sessions()) {
        if (s.session_id() == id) return s;
    }
    return {};
}

struct Sample {
    const char* config;
    const char* scene;
};

class DistributedFrame : public ::testing::TestWithParam<Sample> {};

// Lossless transfer (LZ4 color, raw depth): the distributed pipeline does
// exactly what one process does, so every pixel is equal.
TEST_P(DistributedFrame, EqualsTheInProcessFrameBitExactly) {
    const auto folder = test_folder();
    // Two pipes each: the CAVE's nodes have two.
    auto server = start_server(folder, {"--local-workers", "4", "--local-pipes", "2"});
    ASSERT_TRUE(wait_until([&] { return alive(server.endpoint) == 4; }, startup))
        << read_text(server.log);
    const std::string id = submit(server, folder, GetParam().config, GetParam().scene);
    ASSERT_FALSE(id.empty());
    const Pixels distributed = read_png(fetch(server, folder, id, "distributed"));
    const Pixels in_place = read_png(render_in_place(folder, GetParam().config, GetParam().scene));
    ASSERT_EQ(distributed.width, 320);
    ASSERT_EQ(distributed.height, 256);
    ASSERT_EQ(in_place.width, 320);
    EXPECT_TRUE(distributed.rgba == in_place.rgba)
        << "PSNR " << psnr(distributed, in_place) << " dB\n"
        << read_text(server.log);
}

INSTANTIATE_TEST_SUITE_P(
    SampleConfigs, DistributedFrame,
    ::testing::Values(Sample{"1-window.eqc", "sphere.json"}, Sample{"2D-2.eqc", "sphere.json"},
                      Sample{"2D-3.eqc", "dragon.json"}, Sample{"2D-4.eqc", "sphere.json"},
                      Sample{"DB-2-ds.eqc", "sphere.json"}, Sample{"DB-3-ds.eqc", "dragon.json"},
                      Sample{"DB-4-ds.eqc", "sphere.json"}, Sample{"DB-4-bs.eqc", "sphere.json"},
                      Sample{"eye.eqc", "sphere.json"}, Sample{"eye-2D.eqc", "sphere.json"},
                      Sample{"wall-2x2.eqc", "sphere.json"}, Sample{"cave-4.eqc", "sphere.json"},
                      Sample{"volume-DB-alpha.eqc", "head.json"}),
    [](const auto& sample) {
        std::string name = fs::path(sample.param.config).stem().string();
        for (char& c : name) {
            if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
        }
        return name;
    });

TEST(Sessions, JpegTransferStaysCloseToTheLosslessFrame) {
    const auto folder = test_folder();
    auto server = start_server(folder, {"--local-workers", "4"});
    ASSERT_TRUE(wait_until([&] { return alive(server.endpoint) == 4; }, startup))
        << read_text(server.log);
    const std::string id =
        submit(server, folder, "2D-4.eqc", "dragon.json", {"--codec", "jpeg:90"});
    const Pixels jpeg = read_png(fetch(server, folder, id, "jpeg"));
    const Pixels exact = read_png(render_in_place(folder, "2D-4.eqc", "dragon.json"));
    ASSERT_EQ(jpeg.rgba.size(), exact.rgba.size());
    const double db = psnr(jpeg, exact);
    std::cout << "2D-4, dragon, 320x256, tiles and final image as jpeg:90: PSNR " << db
              << " dB against the lossless frame\n";
    // JPEG at quality 90 of shaded renders measures about 40 dB
    // (docs/accuracy_vs_time.md); 35 dB leaves room for 4:2:0 chroma at the
    // dragon's silhouette against the background.
    EXPECT_GT(db, 35.0);
    EXPECT_LT(db, INFINITY) << "lossy transfer must not be bit-exact";
}

TEST(Sessions, BadConfigIsRefusedWithItsPlaceAndTheServerGoesOn) {
    const auto folder = test_folder();
    auto server = start_server(folder, {"--local-workers", "1"});
    ASSERT_TRUE(wait_until([&] { return alive(server.endpoint) == 1; }, startup));
    const auto bad = folder / "bad.eqc";
    {
        std::ofstream out(bad);
        out << "server { config { node { pipe { window { channel { name \"c\" } } } }\n"
               "compound { channel \"nowhere\" } } }\n";
    }
    EXPECT_EQ(run({bin + "/tessera", "submit", bad.string(), "--scene",
                   (source / "configs/scenes/sphere.json").string(), "--server", server.endpoint},
                  folder, "bad"),
              1);
    EXPECT_THAT(read_text(folder / "bad.err"), HasSubstr("bad.eqc:2:"));
    EXPECT_THAT(read_text(folder / "bad.err"), HasSubstr("nowhere"));
    // Still serving: a good session renders.
    const std::string id = submit(server, folder, "1-window.eqc", "sphere.json");
    EXPECT_EQ(read_png(fetch(server, folder, id, "good")).width, 320);
}

TEST(Sessions, LostAgentFailsItsSessionWithTheReasonAndOtherSessionsGoOn) {
    const auto folder = test_folder();
    auto server =
        start_server(folder, {"--heartbeat-interval-ms", "250", "--heartbeat-timeout-ms", "1500"});
    std::vector<std::unique_ptr<Process>> agents;
    for (const char* name : {"a", "b", "c"}) {
        agents.push_back(std::make_unique<Process>(
            std::vector<std::string>{bin + "/tessera-worker", "join", server.endpoint, "--name",
                                     name, "--host", "127.0.0.1"},
            folder / (std::string(name) + ".out"), folder / (std::string(name) + ".err")));
    }
    ASSERT_TRUE(wait_until([&] { return alive(server.endpoint) == 3; }, startup))
        << read_text(server.log);
    // Placement takes agents in registration order: 2D-2 gets two, 1-window the third.
    const std::string doomed = submit(server, folder, "2D-2.eqc", "sphere.json");
    fetch(server, folder, doomed, "doomed");
    const std::string survivor = submit(server, folder, "1-window.eqc", "sphere.json");
    fetch(server, folder, survivor, "survivor");

    const auto status = tessera::server::query_status(server.endpoint, milliseconds(3000));
    std::string victim;
    for (const auto& agent : status.agents()) {
        if (agent.pipes(0).holder() == doomed) victim = agent.name();
    }
    ASSERT_FALSE(victim.empty());
    agents[std::size_t(victim[0] - 'a')]->signal(SIGKILL);

    ASSERT_TRUE(
        wait_until([&] { return session_info(server, doomed).state() == v1::SESSION_STATE_FAILED; },
                   milliseconds(20000)))
        << read_text(server.log);
    EXPECT_THAT(session_info(server, doomed).error(), HasSubstr("agent '" + victim + "'"));
    EXPECT_THAT(session_info(server, doomed).error(), HasSubstr("lost"));

    // The other session renders a new frame on demand.
    auto more = tessera::server::envelope();
    more.mutable_render_frames()->set_session_id(survivor);
    more.mutable_render_frames()->set_count(1);
    tessera::server::request(server.endpoint, more, milliseconds(3000), "render");
    EXPECT_EQ(run({bin + "/tessera", "frame", survivor, "--server", server.endpoint, "-o",
                   (folder / "after.png").string(), "--after", "0"},
                  folder, "after"),
              0)
        << read_text(folder / "after.err") << read_text(server.log);
    EXPECT_THAT(read_text(folder / "after.out"), HasSubstr("frame 1 "));
    // A frame of the failed session is refused with the reason.
    EXPECT_EQ(run({bin + "/tessera", "frame", doomed, "--server", server.endpoint, "-o",
                   (folder / "never.png").string(), "--after", "0", "--timeout-ms", "2000"},
                  folder, "never"),
              1);
    EXPECT_THAT(read_text(folder / "never.err"), HasSubstr("lost"));
}

TEST(Sessions, MalformedMessagesToRenderClientsAndReportsAreDroppedAndRenderingGoesOn) {
    const auto folder = test_folder();
    auto server = start_server(folder, {"--local-workers", "2"});
    ASSERT_TRUE(wait_until([&] { return alive(server.endpoint) == 2; }, startup));
    const std::string id = submit(server, folder, "2D-2.eqc", "sphere.json");
    fetch(server, folder, id, "first");
    // The render clients log where their inboxes are.
    const std::regex inbox_line(R"(inbox (tcp://127\.0\.0\.1:\d+))");
    std::smatch m;
    const std::string log = read_text(server.log);
    ASSERT_TRUE(std::regex_search(log, m, inbox_line)) << log;

    zmq::context_t context{1};
    zmq::socket_t push{context, zmq::socket_type::push};
    push.set(zmq::sockopt::linger, 1000);
    push.connect(m[1].str());
    push.send(zmq::str_buffer("\xff\xfe not an envelope"));
    push.send(zmq::str_buffer("head"), zmq::send_flags::sndmore);
    push.send(zmq::str_buffer("a"), zmq::send_flags::sndmore);
    push.send(zmq::str_buffer("b"), zmq::send_flags::sndmore);
    push.send(zmq::str_buffer("c"));
    push.close();

    ASSERT_TRUE(wait_until(
        [&] {
            const auto text = read_text(server.log);
            return text.find("inbox dropped a message: receive: header part") !=
                       std::string::npos &&
                   text.find("inbox dropped a message: receive: message of 4 parts") !=
                       std::string::npos;
        },
        milliseconds(10000)))
        << read_text(server.log);

    // And to the server's report inbox: a final image of no session, and
    // one of a frame the session never sent.
    const std::regex report_line(R"(render clients report to (tcp://127\.0\.0\.1:\d+))");
    ASSERT_TRUE(std::regex_search(log, m, report_line)) << log;
    zmq::socket_t report{context, zmq::socket_type::push};
    report.set(zmq::sockopt::linger, 1000);
    report.connect(m[1].str());
    report.send(zmq::str_buffer("\x01\x02 garbage"));
    {
        v1::FinalImage stray;
        stray.mutable_frame()->set_session_id(id);
        stray.mutable_frame()->set_frame_number(999);
        stray.mutable_frame()->set_color_format(v1::COLOR_FORMAT_RGBA8);
        v1::Envelope envelope;
        envelope.mutable_header()->PackFrom(stray);
        report.send(zmq::buffer(envelope.SerializeAsString()));
    }
    report.close();
    ASSERT_TRUE(wait_until(
        [&] {
            const auto text = read_text(server.log);
            return text.find("report inbox dropped a message: receive: header part") !=
                       std::string::npos &&
                   text.find("final image of frame 999, which is not under way") !=
                       std::string::npos;
        },
        milliseconds(10000)))
        << read_text(server.log);

    auto more = tessera::server::envelope();
    more.mutable_render_frames()->set_session_id(id);
    more.mutable_render_frames()->set_count(1);
    tessera::server::request(server.endpoint, more, milliseconds(3000), "render");
    EXPECT_EQ(run({bin + "/tessera", "frame", id, "--server", server.endpoint, "-o",
                   (folder / "second.png").string(), "--after", "0"},
                  folder, "second"),
              0)
        << read_text(folder / "second.err") << read_text(server.log);
}

TEST(Sessions, ContinuousSessionWithLatencyRendersFrameAfterFrame) {
    const auto folder = test_folder();
    auto server = start_server(folder, {"--local-workers", "2"});
    ASSERT_TRUE(wait_until([&] { return alive(server.endpoint) == 2; }, startup));
    const std::string id = submit(server, folder, "2D-2.eqc", "sphere.json",
                                  {"--continuous", "--latency", "2", "--orbit", "5"});
    ASSERT_TRUE(wait_until([&] { return session_info(server, id).frames_done() >= 10; },
                           milliseconds(60000)))
        << read_text(server.log);
    const auto info = session_info(server, id);
    EXPECT_EQ(info.state(), v1::SESSION_STATE_RUNNING);
    EXPECT_EQ(info.latency(), 2u);
    EXPECT_GT(info.frames_per_second(), 0);
    EXPECT_GT(info.last_frame().stages().at("draw"), 0);
    EXPECT_GT(info.last_frame().bytes(), 0u) << "the tile of node2 travels to node1";
    const auto a = read_png(fetch(server, folder, id, "early"));
    // JPEG on demand, for viewers that want it smaller.
    EXPECT_EQ(run({bin + "/tessera", "frame", id, "--server", server.endpoint, "-o",
                   (folder / "early.jpg").string()},
                  folder, "jpeg"),
              0)
        << read_text(folder / "jpeg.err");
    EXPECT_EQ(read_text(folder / "early.jpg").substr(0, 2), "\xff\xd8") << "a JPEG stream";
    std::this_thread::sleep_for(milliseconds(500));
    EXPECT_EQ(run({bin + "/tessera", "close", id, "--server", server.endpoint}, folder, "close"),
              0);
    EXPECT_THAT(read_text(folder / "close.out"), HasSubstr("closed"));
    const auto status = tessera::server::query_status(server.endpoint, milliseconds(3000));
    for (const auto& agent : status.agents()) {
        EXPECT_EQ(agent.pipes(0).holder(), "") << "closing frees the pipes";
    }
    EXPECT_EQ(a.width, 320);
}

}  // namespace
}  // namespace tessera::integration

namespace tessera::integration {
namespace {

// The same commands through the HTTP API (`--server http://HOST:PORT`).
TEST(Sessions, CommandsSpeakTheHttpApiToo) {
    const auto folder = test_folder();
    const auto out = folder / "server.out";
    Process server(
        {bin + "/tessera-server", "--workers", "tcp://127.0.0.1:0", "--listen", "127.0.0.1:0",
         "--local-workers", "2", "--local-backend", "synthetic", "--admin-token", "cli-token"},
        out, folder / "server.err");
    std::smatch m;
    const std::regex http_line(R"(http: (http://127\.0\.0\.1:\d+))");
    ASSERT_TRUE(wait_until(
        [&] {
            const auto text = read_text(out);
            return std::regex_search(text, m, http_line);
        },
        milliseconds(10000)))
        << read_text(folder / "server.err");
    const std::string text = read_text(out);
    ASSERT_TRUE(std::regex_search(text, m, http_line));
    const std::string url = m[1].str();
    const std::string control = text.substr(9, text.find('\n') - 9);
    ASSERT_TRUE(wait_until([&] { return alive(control) == 2; }, startup));

    ASSERT_EQ(run({bin + "/tessera", "submit", (source / "configs/2D-2.eqc").string(), "--scene",
                   (source / "configs/scenes/sphere.json").string(), "--server", url, "--api-key",
                   "cli-token", "--window", "320x256"},
                  folder, "submit"),
              0)
        << read_text(folder / "submit.err");
    std::string id = read_text(folder / "submit.out");
    id = id.substr(0, id.find('\n'));
    EXPECT_EQ(id, "s1");
    ASSERT_EQ(run({bin + "/tessera", "frame", id, "--server", url, "--api-key", "cli-token", "-o",
                   (folder / "f.png").string()},
                  folder, "frame"),
              0)
        << read_text(folder / "frame.err");
    EXPECT_EQ(read_text(folder / "frame.out"), "frame 0 -> " + (folder / "f.png").string() + "\n");
    EXPECT_EQ(read_png(folder / "f.png").width, 320);
    ASSERT_EQ(run({bin + "/tessera", "sessions", "--server", url, "--api-key", "cli-token"}, folder,
                  "sessions"),
              0);
    EXPECT_THAT(read_text(folder / "sessions.out"), HasSubstr("s1  running"));
    // A reservation of both pipes, and one more refused naming it.
    ASSERT_EQ(run({bin + "/tessera", "reserve", "--pipes", "2", "--minutes", "5", "--server", url,
                   "--api-key", "cli-token"},
                  folder, "reserve"),
              0)
        << read_text(folder / "reserve.err");
    EXPECT_THAT(read_text(folder / "reserve.out"), StartsWith("r1  "));
    EXPECT_EQ(run({bin + "/tessera", "reserve", "--pipes", "1", "--server", url, "--api-key",
                   "cli-token"},
                  folder, "reserve"),
              1);
    EXPECT_THAT(read_text(folder / "reserve.err"), HasSubstr("answered 409 aborted"));
    EXPECT_THAT(read_text(folder / "reserve.err"), HasSubstr("r1"));
    // Without a key the API refuses, and says so.
    EXPECT_EQ(run({bin + "/tessera", "sessions", "--server", url, "--api-key", "wrong"}, folder,
                  "sessions"),
              1);
    EXPECT_THAT(read_text(folder / "sessions.err"), HasSubstr("answered 401 unauthenticated"));
    // The API's errors come back with their code.
    EXPECT_EQ(run({bin + "/tessera", "close", "s9", "--server", url, "--api-key", "cli-token"},
                  folder, "close"),
              1);
    EXPECT_THAT(read_text(folder / "close.err"), HasSubstr("answered 404 not_found"));
    EXPECT_EQ(run({bin + "/tessera", "close", id, "--server", url, "--api-key", "cli-token"},
                  folder, "close"),
              0);
}

}  // namespace
}  // namespace tessera::integration
