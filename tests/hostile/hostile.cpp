#include "hostile.hpp"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace tessera::hostile {

std::string nested(std::size_t depth) { return std::string(depth, '['); }

std::string code_of(const HttpResponse& response) {
    try {
        return json::parse(response.body).value("code", "");
    } catch (const json::exception&) {
        return "(not JSON: " + response.body.substr(0, 80) + ")";
    }
}

std::string message_of(const HttpResponse& response) {
    try {
        return json::parse(response.body).value("message", "");
    } catch (const json::exception&) {
        return response.body;
    }
}

fs::path test_folder_again(const fs::path& folder) {
    const fs::path again = folder / "again";
    fs::create_directories(again);
    return again;
}

std::set<std::string> sockets_of(pid_t pid) {
    std::set<std::string> out;
    const fs::path fds = "/proc/" + std::to_string(pid) + "/fd";
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(fds, ec)) {
        const auto target = fs::read_symlink(entry.path(), ec);
        if (!ec && target.string().rfind("socket:", 0) == 0) out.insert(target.string());
    }
    return out;
}

std::vector<pid_t> children_of(pid_t pid) {
    std::vector<pid_t> out;
    for (const auto& entry : fs::directory_iterator("/proc")) {
        const std::string name = entry.path().filename().string();
        if (name.find_first_not_of("0123456789") != std::string::npos) continue;
        std::ifstream stat(entry.path() / "stat");
        std::string line;
        std::getline(stat, line);
        // pid (comm) state ppid ...: comm may hold spaces, so after the last ')'.
        const auto close = line.rfind(')');
        if (close == std::string::npos) continue;
        std::istringstream rest(line.substr(close + 2));
        char state = 0;
        pid_t parent = 0;
        rest >> state >> parent;
        if (parent == pid) out.push_back(std::stoi(name));
    }
    return out;
}

void Hostile::SetUpTestSuite() {
    // No test runs yet, so the folder is the suite's own.
    folder_ = new fs::path(fs::temp_directory_path() /
                           ("tessera-" + std::to_string(getpid()) + "-Hostile"));
    fs::remove_all(*folder_);
    const fs::path data = *folder_ / "data-files";
    fs::create_directories(data);
    fs::create_directories(*folder_ / "outside");
    std::ofstream(*folder_ / "outside" / "secret.raw") << std::string(64, 'x');
    fs::create_symlink(*folder_ / "outside" / "secret.raw", data / "link.raw");
    fs::create_symlink(*folder_ / "outside" / "absent.raw", data / "dangling.raw");
    // The server's scenes read from here (and the samples' folder).
    setenv("TESSERA_DATA_DIR", data.c_str(), 1);
    server_ = new TestServer(
        *folder_, {"--admin-token", admin_token, "--metrics-token", metrics_token, "--join-token",
                   join_token, "--data", (*folder_ / "state").string(), "--local-workers", "2",
                   "--local-backend", "synthetic", "--max-sessions-per-application", "2",
                   "--max-reservations-per-application", "1", "--max-queued", "8"});
    auto admin = server_->client(admin_token);
    ASSERT_TRUE(server_->wait_for_nodes(*admin, 2, startup)) << server_->log();
    for (const char* name : {"alpha", "beta"}) {
        const auto made = admin->send("POST", "/v1/applications", json{{"name", name}}.dump());
        ASSERT_EQ(made.status, 201) << made.body;
        (name == std::string("alpha") ? alpha_key_ : beta_key_) =
            json::parse(made.body)["api_key"].get<std::string>();
    }
}

void Hostile::TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
    // The server's logs stay where a test failed, to say why.
    if (!::testing::UnitTest::GetInstance()->current_test_suite()->failed_test_count()) {
        std::error_code ignored;
        fs::remove_all(*folder_, ignored);
    }
    delete folder_;
    unsetenv("TESSERA_DATA_DIR");
}

void Hostile::TearDown() {
    auto nobody = server_->client("");
    EXPECT_EQ(nobody->send("GET", "/healthz").status, 200) << server_->log();
}

HttpResponse Hostile::open_inline(HttpClient& as, const std::string& scene, json extra) {
    json body = {{"config", "1-window"}, {"scene_inline", scene}, {"width", 64}, {"height", 48}};
    body.update(extra);
    return as.send("POST", "/v1/sessions", body.dump());
}

}  // namespace tessera::hostile
