#include "http_server_process.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "tessera/server/http_client.hpp"

namespace tessera::bench {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

std::string read_text(const std::filesystem::path& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

}  // namespace

HttpServerProcess::HttpServerProcess(const HttpServerSpec& spec, milliseconds startup)
    : out_(spec.log_folder / "server.out"), err_(spec.log_folder / "server.err") {
    if (access(spec.executable.c_str(), X_OK) != 0) {
        throw std::runtime_error(fmt::format("server: '{}' is not an executable: {}",
                                             spec.executable.string(), std::strerror(errno)));
    }
    std::vector<std::string> args{spec.executable.string(),
                                  "--workers",
                                  "tcp://127.0.0.1:0",
                                  "--listen",
                                  "127.0.0.1:0",
                                  "--local-workers",
                                  std::to_string(spec.workers),
                                  "--local-backend",
                                  spec.backend,
                                  "--admin-token",
                                  spec.admin_token,
                                  "--log-level",
                                  spec.log_level};
    std::vector<char*> argv;
    for (auto& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    const std::string out_path = out_.string(), err_path = err_.string();
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error(std::string("server: fork: ") + std::strerror(errno));
    if (pid_ == 0) {
        // Only async-signal-safe calls between fork and exec. SIGTERM when
        // this process dies, so that the server still stops its agents.
        prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (getppid() != parent) _exit(1);
        const int out_fd = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int err_fd = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (out_fd < 0 || err_fd < 0) _exit(126);
        dup2(out_fd, STDOUT_FILENO);
        dup2(err_fd, STDERR_FILENO);
        close(out_fd);
        close(err_fd);
        execv(argv[0], argv.data());
        _exit(127);
    }
    try {
        const auto deadline = Clock::now() + startup;
        const std::regex http_line(R"(http: http://127\.0\.0\.1:(\d+))");
        while (port_ == 0) {
            check_alive();
            const std::string text = read_text(out_);
            std::smatch m;
            if (std::regex_search(text, m, http_line)) {
                port_ = static_cast<unsigned short>(std::stoi(m[1].str()));
                break;
            }
            if (Clock::now() >= deadline) {
                throw std::runtime_error(
                    fmt::format("server: no http line on its output within {} ms; its log:\n{}",
                                startup.count(), log_tail()));
            }
            std::this_thread::sleep_for(milliseconds(20));
        }
        server::HttpClient client("127.0.0.1", port_);
        client.set_bearer(spec.admin_token);
        while (true) {
            check_alive();
            std::size_t nodes = 0;
            try {
                const auto got = client.send("GET", "/v1/nodes");
                if (got.status == 200) nodes = nlohmann::json::parse(got.body)["nodes"].size();
            } catch (const std::runtime_error&) {
                // A busy server answers late; the deadline below bounds the wait.
            }
            if (nodes >= std::size_t(spec.workers)) break;
            if (Clock::now() >= deadline) {
                throw std::runtime_error(
                    fmt::format("server: {} of {} agents up after {} ms; its log:\n{}", nodes,
                                spec.workers, startup.count(), log_tail()));
            }
            std::this_thread::sleep_for(milliseconds(100));
        }
    } catch (...) {
        stop(milliseconds(5000));
        throw;
    }
}

HttpServerProcess::~HttpServerProcess() { stop(milliseconds(5000)); }

void HttpServerProcess::stop(milliseconds grace) {
    if (exited_ || pid_ <= 0) return;
    kill(pid_, SIGTERM);
    const auto deadline = Clock::now() + grace;
    while (Clock::now() < deadline) {
        if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
            exited_ = true;
            return;
        }
        std::this_thread::sleep_for(milliseconds(20));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    exited_ = true;
}

void HttpServerProcess::check_alive() {
    if (exited_) throw std::runtime_error("server: it exited; its log:\n" + log_tail());
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        const std::string how = WIFEXITED(status)
                                    ? fmt::format("exited with status {}", WEXITSTATUS(status))
                                    : fmt::format("was killed by signal {}", WTERMSIG(status));
        throw std::runtime_error(fmt::format("server: it {}; its log:\n{}", how, log_tail()));
    }
}

std::size_t HttpServerProcess::rss_bytes() const {
    std::ifstream in(fmt::format("/proc/{}/status", pid_));
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("VmRSS:", 0) == 0) {
            std::istringstream fields(line.substr(6));
            std::size_t kib = 0;
            fields >> kib;
            return kib * 1024;
        }
    }
    return 0;
}

std::string HttpServerProcess::log_tail(std::size_t bytes) const {
    const std::string text = read_text(err_);
    return text.size() <= bytes ? text : "..." + text.substr(text.size() - bytes);
}

}  // namespace tessera::bench
