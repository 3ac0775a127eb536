// Sessions end to end: a real tessera-server with real agents renders every
// sample config distributed, and the final image equals what one process
// renders in place; bad input to the server or to a render client is refused and logged.
#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <memory>
#include <regex>
#include <thread>
#include <zmq.hpp>

#include "process.hpp"
#include "session_client.hpp"
#include "tessera/server/http_client.hpp"
#include "tessera/transport/shared_memory.hpp"
#include "tessera/v1/agent.pb.h"
#include "tessera/v1/frame_transfer.pb.h"
#include "tessera/v1/service.pb.h"
#include "tessera/v1/session.pb.h"
#include "test_server.hpp"

namespace tessera::integration {
namespace {

namespace fs = std::filesystem;
namespace v1 = tessera::v1;
using std::chrono::milliseconds;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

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
    TestServer server(folder, with_tokens({"--local-workers", "4", "--local-pipes", "2"}));
    ASSERT_TRUE(wait_until([&] { return alive(server) == 4; }, startup)) << server.log();
    const std::string id = submit(server, folder, GetParam().config, GetParam().scene);
    ASSERT_FALSE(id.empty());
    const Pixels distributed = read_png(fetch(server, folder, id, "distributed"));
    const Pixels in_place = read_png(render_in_place(folder, GetParam().config, GetParam().scene));
    ASSERT_EQ(distributed.width, 320);
    ASSERT_EQ(distributed.height, 256);
    ASSERT_EQ(in_place.width, 320);
    EXPECT_TRUE(distributed.rgba == in_place.rgba)
        << "PSNR " << psnr(distributed, in_place) << " dB\n"
        << server.log();
}

INSTANTIATE_TEST_SUITE_P(
    SampleConfigs, DistributedFrame,
    ::testing::Values(Sample{"1-window.eqc", "sphere.json"}, Sample{"2D-2.eqc", "sphere.json"},
                      Sample{"2D-3.eqc", "dragon.json"}, Sample{"2D-4.eqc", "sphere.json"},
                      Sample{"DB-2-ds.eqc", "sphere.json"}, Sample{"DB-3-ds.eqc", "dragon.json"},
                      Sample{"DB-4-ds.eqc", "sphere.json"}, Sample{"DB-4-bs.eqc", "sphere.json"},
                      Sample{"DB-6-rk.eqc", "sphere.json"}, Sample{"eye.eqc", "sphere.json"},
                      Sample{"eye-2D.eqc", "sphere.json"}, Sample{"wall-2x2.eqc", "sphere.json"},
                      Sample{"cave-4.eqc", "sphere.json"},
                      Sample{"volume-DB-alpha.eqc", "head.json"}),
    [](const auto& sample) {
        std::string name = fs::path(sample.param.config).stem().string();
        for (char& c : name) {
            if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
        }
        return name;
    });

// Effects that work on the composited frame (ambient occlusion, FXAA) and
// shadows baked from the whole scene, across agents: the destination's
// agent finishes the frame it assembled from the others' tiles and ranges,
// depth included, into the one process's frame bit for bit.
TEST(Sessions, EffectsOfTheWholeFrameAcrossAgentsEqualTheInProcessFrame) {
    const auto folder = test_folder();
    const fs::path scene = folder / "effects.json";
    std::ofstream(scene) << R"({"background": [0.1, 0.1, 0.15],
        "effects": ["lighting", "shadows", "ambient_occlusion", "fxaa"],
        "lights": [{"kind": "scene", "position": [1, 1, 1]}],
        "meshes": [{"shape": "sphere", "triangles": 4000, "color": [0.9, 0.6, 0.3]},
                   {"shape": "wave", "triangles": 8000, "color": [0.7, 0.8, 0.9]}]})";
    TestServer server(folder, with_tokens({"--local-workers", "2"}));
    ASSERT_TRUE(wait_until([&] { return alive(server) == 2; }, startup)) << server.log();
    for (const std::string config : {"2D-2.eqc", "DB-2-ds.eqc"}) {
        const std::string id = submit(server, folder, config, scene.string());
        ASSERT_FALSE(id.empty()) << config;
        const Pixels distributed = read_png(fetch(server, folder, id, "distributed"));
        const Pixels in_place = read_png(render_in_place(folder, config, scene.string()));
        EXPECT_TRUE(distributed.rgba == in_place.rgba)
            << config << ": PSNR " << psnr(distributed, in_place) << " dB\n"
            << server.log();
        EXPECT_EQ(run(tessera_command(server, {"close", id}), folder, "close"), 0)
            << read_text(folder / "close.err");
    }
}

// The folders of local links under `runtime`: the server's and each
// session's render clients'.
std::vector<fs::path> local_folders(const fs::path& runtime) {
    std::vector<fs::path> found;
    for (const auto& entry : fs::directory_iterator(runtime)) {
        if (entry.path().filename().string().starts_with("tessera-")) found.push_back(entry);
    }
    return found;
}

// A DB-2-ds session of the sphere on `server`'s two local agents, with
// `options` for `tessera submit`, whose frame must equal the in-place one;
// its id, empty when it did not open.
std::string two_agents_render_db_2(const TestServer& server, const fs::path& folder,
                                   const std::vector<std::string>& options = {}) {
    if (!wait_until([&] { return alive(server) == 2; }, startup)) {
        ADD_FAILURE() << "the two local agents never joined\n" << server.log();
        return {};
    }
    const std::string id = submit(server, folder, "DB-2-ds.eqc", "sphere.json", options);
    if (id.empty()) return id;
    const Pixels distributed = read_png(fetch(server, folder, id, "distributed"));
    const Pixels in_place = read_png(render_in_place(folder, "DB-2-ds.eqc", "sphere.json"));
    EXPECT_TRUE(distributed.rgba == in_place.rgba) << "PSNR " << psnr(distributed, in_place);
    return id;
}

// The shared memory folders of `session`'s render clients under `root`.
std::vector<fs::path> shared_memory_folders(const fs::path& root, const std::string& session) {
    // As the render client names its pool: the id's first 32 name characters.
    std::string name;
    for (const char c : session) {
        if (name.size() < 32 && (std::isalnum(static_cast<unsigned char>(c)) || c == '-'))
            name += c;
    }
    const std::string prefix = "tessera-shm-" + name + "-";
    std::vector<fs::path> found;
    for (const auto& entry : fs::directory_iterator(root)) {
        if (entry.path().filename().string().starts_with(prefix)) found.push_back(entry);
    }
    return found;
}

// Render clients on one host and user send frame parts and final images
// through ipc:// sockets in private folders, not CURVE over TCP, and the
// planes of frame parts through shared memory; the frame is the same, and
// the folders go with the session and the server.
TEST(Sessions, PeersOnOneHostLinkThroughPrivateLocalSocketsThatGoWithTheSession) {
    const auto folder = test_folder();
    // Short: a socket's path has at most 107 bytes, and the test folder's
    // name is long (where it is longer, the links fall back to TCP).
    std::string pattern = "/tmp/tessera-runtime-XXXXXX";
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    const fs::path runtime = pattern;
    ASSERT_EQ(::setenv("XDG_RUNTIME_DIR", runtime.c_str(), 1), 0);
    // Segments in a folder of this test's own: sessions of other tests
    // running beside it have the same ids.
    std::string memory_pattern =
        std::string(transport::shared_memory_root) + "/sessions-test-XXXXXX";
    ASSERT_NE(::mkdtemp(memory_pattern.data()), nullptr);
    const fs::path memory = memory_pattern;
    ASSERT_EQ(::setenv("TESSERA_SHARED_MEMORY", memory.c_str(), 1), 0);
    std::vector<fs::path> during;
    {
        TestServer server(folder, with_tokens({"--local-workers", "2"}));
        // Raw planes: compressed, the sphere's would be smaller than
        // min_plane_bytes, and those go through the socket.
        const std::string id =
            two_agents_render_db_2(server, folder, {"--codec", "raw", "--depth-codec", "raw"});
        ASSERT_FALSE(id.empty());
        const std::string log = server.log();
        EXPECT_THAT(log, HasSubstr("1 peer inbox(es) through ipc:// on this host, 0 over TCP"));
        EXPECT_THAT(log, HasSubstr("reports to ipc://" + runtime.string() + "/tessera-server-"));
        EXPECT_THAT(log, HasSubstr("planes to peers on this host go through shared memory in"));
        EXPECT_THAT(log, HasSubstr("planes to the server go through shared memory in"));
        const auto shared = shared_memory_folders(memory, id);
        // Two pools per render client: its planes to peers, its final images.
        EXPECT_EQ(shared.size(), 4u);
        for (const auto& made : shared) {
            EXPECT_EQ(fs::status(made).permissions(), fs::perms::owner_all) << made;
        }
        // The sphere's part of the other half of the window is about
        // 116x58 pixels: 26 KB in each plane, above min_plane_bytes; the
        // final image is the whole window.
        const auto used = [&](const std::string& what) {
            return std::any_of(shared.begin(), shared.end(), [&](const fs::path& f) {
                return f.filename().string().find("-" + what + "-") != std::string::npos &&
                       fs::exists(f / "segment-1");
            });
        };
        EXPECT_TRUE(used("peers")) << "no frame part went through shared memory";
        EXPECT_TRUE(used("final")) << "no final image went through shared memory";
        during = local_folders(runtime);
        // The server's and the session's two render clients'.
        EXPECT_EQ(during.size(), 3u);
        for (const auto& made : during) {
            EXPECT_EQ(fs::status(made).permissions(), fs::perms::owner_all) << made;
        }
        EXPECT_EQ(run(tessera_command(server, {"close", id}), folder, "close"), 0)
            << read_text(folder / "close.err");
        EXPECT_TRUE(wait_until([&] { return local_folders(runtime).size() == 1; }, startup))
            << "the session's folders outlived it";
        EXPECT_TRUE(wait_until([&] { return shared_memory_folders(memory, id).empty(); }, startup))
            << "the session's shared memory outlived it";
        EXPECT_TRUE(server.stop());
    }
    EXPECT_TRUE(local_folders(runtime).empty()) << "the server's folder outlived it";
    fs::remove_all(runtime);
    ::unsetenv("TESSERA_SHARED_MEMORY");
    fs::remove_all(memory);
}

// Where no private folder can be made, every link is CurveZMQ over TCP
// and the frame is the same.
TEST(Sessions, WithoutAFolderForLocalSocketsPeersLinkOverTcp) {
    const auto folder = test_folder();
    ASSERT_EQ(::setenv("XDG_RUNTIME_DIR", (folder / "no-such-folder").c_str(), 1), 0);
    TestServer server(folder, with_tokens({"--local-workers", "2"}));
    ASSERT_FALSE(two_agents_render_db_2(server, folder).empty());
    const std::string log = server.log();
    EXPECT_THAT(log, HasSubstr("render clients report over TCP only: no local report inbox"));
    EXPECT_THAT(log, HasSubstr("0 peer inbox(es) through ipc:// on this host, 1 over TCP"));
    EXPECT_THAT(log, HasSubstr("reports to tcp://"));
}

TEST(Sessions, JpegTransferStaysCloseToTheLosslessFrame) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({"--local-workers", "4"}));
    ASSERT_TRUE(wait_until([&] { return alive(server) == 4; }, startup)) << server.log();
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

// JPEG takes rgba8 only: slabs that blend travel in half floats, as lz4,
// and the session's final image still goes as JPEG.
TEST(Sessions, JpegSessionsCarryBlendedSlabsInFloats) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({"--local-workers", "4"}));
    ASSERT_TRUE(wait_until([&] { return alive(server) == 4; }, startup)) << server.log();
    const std::string id =
        submit(server, folder, "volume-DB-alpha.eqc", "head.json", {"--codec", "jpeg:90"});
    ASSERT_FALSE(id.empty()) << server.log();
    const Pixels jpeg = read_png(fetch(server, folder, id, "jpeg"));
    const Pixels exact = read_png(render_in_place(folder, "volume-DB-alpha.eqc", "head.json"));
    ASSERT_EQ(jpeg.rgba.size(), exact.rgba.size());
    // As the tiles above: quality 90 keeps about 40 dB of a render.
    EXPECT_GT(psnr(jpeg, exact), 35.0) << server.log();
    EXPECT_THAT(server.log(), HasSubstr("frames read back in floats, which blend, go as lz4"));
}

TEST(Sessions, BadConfigIsRefusedWithItsPlaceAndTheServerGoesOn) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({"--local-workers", "1"}));
    ASSERT_TRUE(wait_until([&] { return alive(server) == 1; }, startup));
    const auto bad = folder / "bad.eqc";
    {
        std::ofstream out(bad);
        out << "server { config { node { pipe { window { channel { name \"c\" } } } }\n"
               "compound { channel \"nowhere\" } } }\n";
    }
    EXPECT_EQ(run(tessera_command(server, {"submit", bad.string(), "--scene",
                                           (source / "configs/scenes/sphere.json").string()}),
                  folder, "bad"),
              1);
    // Sent inline, the config is named as the API names the field.
    EXPECT_THAT(read_text(folder / "bad.err"), HasSubstr("config_text:2:"));
    EXPECT_THAT(read_text(folder / "bad.err"), HasSubstr("nowhere"));
    // Still serving: a good session renders.
    const std::string id = submit(server, folder, "1-window.eqc", "sphere.json");
    EXPECT_EQ(read_png(fetch(server, folder, id, "good")).width, 320);
}

TEST(Sessions, ContinuousSessionWithLatencyRendersFrameAfterFrame) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({"--local-workers", "2"}));
    ASSERT_TRUE(wait_until([&] { return alive(server) == 2; }, startup));
    const std::string id = submit(server, folder, "2D-2.eqc", "sphere.json",
                                  {"--continuous", "--latency", "2", "--orbit", "5"});
    ASSERT_TRUE(wait_until([&] { return session_info(server, id).session.frames_done() >= 10; },
                           milliseconds(60000)))
        << server.log();
    const auto info = session_info(server, id);
    EXPECT_EQ(info.session.state(), "running");
    EXPECT_EQ(info.session.latency(), 2u);
    EXPECT_GT(info.session.frames_per_second(), 0);
    EXPECT_GT(info.last_frame.stages().at("draw"), 0);
    EXPECT_GT(info.last_frame.bytes(), 0u) << "the tile of node2 travels to node1";
    const auto a = read_png(fetch(server, folder, id, "early"));
    // JPEG on demand, for viewers that want it smaller.
    EXPECT_EQ(run(tessera_command(server, {"frame", id, "-o", (folder / "early.jpg").string()}),
                  folder, "jpeg"),
              0)
        << read_text(folder / "jpeg.err");
    EXPECT_EQ(read_text(folder / "early.jpg").substr(0, 2), "\xff\xd8") << "a JPEG stream";
    std::this_thread::sleep_for(milliseconds(500));
    EXPECT_EQ(run(tessera_command(server, {"close", id}), folder, "close"), 0);
    EXPECT_THAT(read_text(folder / "close.out"), HasSubstr("closed"));
    const auto listed = api<v1::ListNodesResponse>(server, "GET", "/v1/nodes");
    for (const auto& node : listed.nodes()) {
        EXPECT_EQ(node.pipes(0).holder(), "") << "closing frees the pipes";
    }
    EXPECT_EQ(a.width, 320);
}

// DPlex across agents: node1 and node2 draw every other frame whole, the
// framerate equalizer pacing them; each frame shown is the one process's.
TEST(Sessions, DPlexNodesDrawFramesInTurns) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({"--local-workers", "2"}));
    ASSERT_TRUE(wait_until([&] { return alive(server) == 2; }, startup));
    const std::string id =
        submit(server, folder, "DPlex-2.eqc", "sphere.json", {"--continuous", "--latency", "1"});
    ASSERT_TRUE(wait_until([&] { return session_info(server, id).session.frames_done() >= 8; },
                           milliseconds(60000)))
        << server.log();
    const auto info = session_info(server, id);
    EXPECT_EQ(info.session.state(), "running");
    // One channel drew the newest frame: channel1 the even ones, channel2 the odd.
    ASSERT_EQ(info.last_frame.shares_size(), 1) << info.last_frame.DebugString();
    const std::string drew = info.last_frame.shares(0).channel();
    EXPECT_EQ(drew, info.last_frame.frame() % 2 == 0 ? "channel1" : "channel2");
    const Pixels distributed = read_png(fetch(server, folder, id, "dplex"));
    const Pixels in_place = read_png(render_in_place(folder, "DPlex-2.eqc", "sphere.json"));
    EXPECT_TRUE(distributed.rgba == in_place.rgba)
        << "PSNR " << psnr(distributed, in_place) << " dB";
}

}  // namespace
}  // namespace tessera::integration

namespace tessera::integration {
namespace {

// Each command with an application's own key, as a user runs them.
TEST(Sessions, CommandsSpeakTheHttpApi) {
    const auto folder = test_folder();
    TestServer started(folder,
                       with_tokens({"--local-workers", "2", "--local-backend", "synthetic"}));
    ASSERT_TRUE(wait_until([&] { return alive(started) == 2; }, startup));
    const std::string url = "http://127.0.0.1:" + std::to_string(started.port());
    tessera::server::HttpClient admin("127.0.0.1", started.port());
    admin.set_bearer(admin_token);
    const auto made = admin.send("POST", "/v1/applications", R"({"name":"cli"})");
    ASSERT_EQ(made.status, 201) << made.body;
    v1::Application application;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(made.body, &application).ok());
    const std::string key = application.api_key();

    ASSERT_EQ(run({bin + "/tessera", "submit", (source / "configs/2D-2.eqc").string(), "--scene",
                   (source / "configs/scenes/sphere.json").string(), "--url", url, "--api-key", key,
                   "--window", "320x256"},
                  folder, "submit"),
              0)
        << read_text(folder / "submit.err");
    std::string id = read_text(folder / "submit.out");
    id = id.substr(0, id.find('\n'));
    EXPECT_EQ(id, "s1");
    ASSERT_EQ(run({bin + "/tessera", "frame", id, "--url", url, "--api-key", key, "-o",
                   (folder / "f.png").string()},
                  folder, "frame"),
              0)
        << read_text(folder / "frame.err");
    EXPECT_EQ(read_text(folder / "frame.out"), "frame 0 -> " + (folder / "f.png").string() + "\n");
    EXPECT_EQ(read_png(folder / "f.png").width, 320);
    ASSERT_EQ(
        run({bin + "/tessera", "sessions", "--url", url, "--api-key", key}, folder, "sessions"), 0);
    EXPECT_THAT(read_text(folder / "sessions.out"), HasSubstr("s1  running"));
    // A reservation of both pipes, and one more refused naming it.
    ASSERT_EQ(run({bin + "/tessera", "reserve", "--pipes", "2", "--minutes", "5", "--lend",
                   "until_needed", "--url", url, "--api-key", key},
                  folder, "reserve"),
              0)
        << read_text(folder / "reserve.err");
    EXPECT_THAT(read_text(folder / "reserve.out"), StartsWith("r1  "));
    EXPECT_THAT(read_text(folder / "reserve.out"), Not(HasSubstr("not guaranteed")));
    EXPECT_EQ(run({bin + "/tessera", "reserve", "--pipes", "1", "--url", url, "--api-key", key},
                  folder, "reserve"),
              1);
    EXPECT_THAT(read_text(folder / "reserve.err"), HasSubstr("answered 409 aborted"));
    EXPECT_THAT(read_text(folder / "reserve.err"), HasSubstr("r1"));
    // Without a key the API refuses, and says so.
    EXPECT_EQ(
        run({bin + "/tessera", "sessions", "--url", url, "--api-key", "wrong"}, folder, "sessions"),
        1);
    EXPECT_THAT(read_text(folder / "sessions.err"), HasSubstr("answered 401 unauthenticated"));
    // The API's errors come back with their code.
    EXPECT_EQ(
        run({bin + "/tessera", "close", "s9", "--url", url, "--api-key", key}, folder, "close"), 1);
    EXPECT_THAT(read_text(folder / "close.err"), HasSubstr("answered 404 not_found"));
    EXPECT_EQ(run({bin + "/tessera", "close", id, "--url", url, "--api-key", key}, folder, "close"),
              0);
}

}  // namespace
}  // namespace tessera::integration
