#include "session_client.hpp"

#include <sys/wait.h>

#include "tessera/v1/session.pb.h"
// After the protobuf headers: OpenImageIO's byte-swap macros hide the
// functions protobuf's port.h calls.
#include <OpenImageIO/imageio.h>

#include <cmath>

namespace tessera::integration {

namespace fs = std::filesystem;

std::vector<std::string> with_tokens(std::vector<std::string> flags) {
    flags.insert(flags.end(), {"--admin-token", admin_token, "--join-token", join_token});
    return flags;
}

int alive(const TestServer& server) {
    int count = 0;
    const auto listed = api<v1::ListNodesResponse>(server, "GET", "/v1/nodes");
    for (const auto& node : listed.nodes()) count += node.state() == "alive";
    return count;
}

int run(const std::vector<std::string>& argv, const fs::path& folder, const std::string& tag) {
    Process process(argv, folder / (tag + ".out"), folder / (tag + ".err"));
    const auto status = process.wait_for_exit(std::chrono::milliseconds(120000));
    return status && WIFEXITED(*status) ? WEXITSTATUS(*status) : -1;
}

std::vector<std::string> tessera_command(const TestServer& server, std::vector<std::string> words,
                                         const std::string& key) {
    std::vector<std::string> argv{bin + "/tessera"};
    argv.insert(argv.end(), words.begin(), words.end());
    argv.insert(argv.end(),
                {"--url", "http://127.0.0.1:" + std::to_string(server.port()), "--api-key", key});
    return argv;
}

std::unique_ptr<Process> join(const TestServer& server, const fs::path& folder,
                              const std::string& name, int pipes) {
    return std::make_unique<Process>(
        std::vector<std::string>{bin + "/tessera-worker", "join", server.endpoint(), "--join-token",
                                 join_token, "--name", name, "--host", "127.0.0.1", "--pipes",
                                 std::to_string(pipes)},
        folder / (name + ".out"), folder / (name + ".err"));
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

std::string submit(const TestServer& server, const fs::path& folder, const std::string& config,
                   const std::string& scene, std::vector<std::string> flags) {
    std::vector<std::string> words{"submit",   (source / "configs" / config).string(),
                                   "--scene",  (source / "configs/scenes" / scene).string(),
                                   "--window", "320x256"};
    words.insert(words.end(), flags.begin(), flags.end());
    const std::string tag = "submit-" + fs::path(config).stem().string();
    EXPECT_EQ(run(tessera_command(server, words), folder, tag), 0)
        << read_text(folder / (tag + ".err"));
    const std::string id = read_text(folder / (tag + ".out"));
    return id.substr(0, id.find('\n'));
}

fs::path fetch(const TestServer& server, const fs::path& folder, const std::string& id,
               const std::string& name) {
    const auto file = folder / (name + ".png");
    EXPECT_EQ(
        run(tessera_command(server, {"frame", id, "-o", file.string()}), folder, "frame-" + name),
        0)
        << read_text(folder / ("frame-" + name + ".err")) << server.log();
    return file;
}

SessionView session_info(const TestServer& server, const std::string& id) {
    SessionView view{api<v1::Session>(server, "GET", "/v1/sessions/" + id), {}};
    const auto stats = api<v1::SessionStats>(server, "GET", "/v1/sessions/" + id + "/stats");
    if (stats.frames_size() > 0) view.last_frame = stats.frames(stats.frames_size() - 1);
    return view;
}

void render_one_more(const TestServer& server, const std::string& id) {
    (void)api<v1::Session>(server, "POST", "/v1/sessions/" + id + "/frames", R"({"count":1})");
}

}  // namespace tessera::integration
