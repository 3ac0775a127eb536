#include "server_process.hpp"

#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "resident_memory.hpp"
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

struct ProcStat {
    pid_t parent = 0;
    double cpu_seconds = 0;
};

// /proc/PID/stat: after the command in parentheses, the state, the parent
// (field 4) and user and system time in clock ticks (fields 14 and 15).
std::optional<ProcStat> proc_stat(pid_t pid) {
    const std::string text = read_text(fmt::format("/proc/{}/stat", pid));
    const auto close = text.rfind(')');
    if (close == std::string::npos) return std::nullopt;
    std::istringstream fields(text.substr(close + 1));
    std::string state;
    long long parent = 0, skip = 0, utime = 0, stime = 0;
    fields >> state >> parent;
    for (int field = 5; field <= 13; ++field) fields >> skip;
    fields >> utime >> stime;
    if (!fields) return std::nullopt;
    static const double ticks = double(sysconf(_SC_CLK_TCK));
    return ProcStat{pid_t(parent), double(utime + stime) / ticks};
}

}  // namespace

ServerProcess::ServerProcess(const ServerOptions& options, milliseconds startup)
    : options_(options),
      out_(options.log_folder / "server.out"),
      err_(options.log_folder / "server.err") {
    if (access(options.executable.c_str(), X_OK) != 0) {
        throw std::runtime_error(fmt::format("server: '{}' is not an executable: {}",
                                             options.executable.string(), std::strerror(errno)));
    }
    std::vector<std::string> args{options.executable.string(),
                                  "--workers",
                                  "tcp://127.0.0.1:0",
                                  "--local-workers",
                                  std::to_string(options.workers),
                                  "--local-backend",
                                  options.backend,
                                  "--log-level",
                                  options.log_level};
    if (options.admin_token.empty() || options.join_token.empty()) {
        throw std::invalid_argument("server: no admin token or no join token");
    }
    admin_token_ = options.admin_token;
    args.insert(args.end(), {"--listen", "127.0.0.1:0", "--admin-token", options.admin_token,
                             "--join-token", options.join_token});
    pid_ = support::spawn(args, out_, err_, SIGTERM);
    try {
        const auto deadline = Clock::now() + startup;
        // Its first line names the control endpoint, the second the HTTP
        // API, the third the gRPC API.
        const std::regex lines(
            R"(^workers: (tcp://\S+)\nhttp: http://127\.0\.0\.1:(\d+)\ngrpc: (\S+)\n)");
        while (endpoint_.empty()) {
            check_alive();
            const std::string text = read_text(out_);
            std::smatch m;
            if (std::regex_search(text, m, lines)) {
                endpoint_ = m[1].str();
                port_ = static_cast<unsigned short>(std::stoi(m[2].str()));
                grpc_address_ = m[3].str();
                break;
            }
            if (Clock::now() >= deadline) {
                throw std::runtime_error(
                    fmt::format("server: no endpoint on its output within {} ms; its log:\n{}",
                                startup.count(), log_tail()));
            }
            std::this_thread::sleep_for(milliseconds(20));
        }
        while (true) {
            check_alive();
            int alive = 0;
            try {
                server::HttpClient client("127.0.0.1", port_, milliseconds(2000));
                client.set_bearer(admin_token_);
                const auto nodes = client.send("GET", "/v1/nodes");
                if (nodes.status == 200) {
                    const auto listed = nlohmann::json::parse(nodes.body);
                    for (const auto& node : listed["nodes"]) {
                        alive += node.value("state", "") == "alive";
                    }
                }
            } catch (const std::runtime_error&) {
                // A busy server answers late; the deadline below bounds the wait.
            }
            if (alive >= options.workers) break;
            if (Clock::now() >= deadline) {
                throw std::runtime_error(fmt::format(
                    "server: {} of {} agents ({} backend) alive after {} ms; its log:\n{}", alive,
                    options.workers, options.backend, startup.count(), log_tail()));
            }
            std::this_thread::sleep_for(milliseconds(100));
        }
    } catch (...) {
        stop(milliseconds(5000));
        throw;
    }
}

ServerProcess::~ServerProcess() {
    for (const auto& [name, pid] : joined_) {
        kill(pid, SIGTERM);
        waitpid(pid, nullptr, 0);
    }
    stop(milliseconds(5000));
}

void ServerProcess::join_agent(const std::string& name) {
    if (joined_.count(name)) throw std::invalid_argument("agent '" + name + "' joined already");
    const auto worker = options_.executable.parent_path() / "tessera-worker";
    joined_[name] = support::spawn(
        {worker.string(), "join", endpoint_, "--join-token", options_.join_token, "--name", name,
         "--pipes", "1", "--backend", options_.backend, "--host", "127.0.0.1"},
        options_.log_folder / (name + ".out"), options_.log_folder / (name + ".err"), SIGKILL);
}

void ServerProcess::kill_agent(const std::string& name) {
    if (const auto joined = joined_.find(name); joined != joined_.end()) {
        kill(joined->second, SIGKILL);
        waitpid(joined->second, nullptr, 0);
        joined_.erase(joined);
        return;
    }
    // A local agent: the server's child whose command line names it.
    const std::string named = std::string("--name\0", 7) + name + '\0';
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator("/proc", error)) {
        const std::string pid = entry.path().filename().string();
        if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
        const auto stat = proc_stat(pid_t(std::stol(pid)));
        if (!stat || stat->parent != pid_) continue;
        if (read_text(entry.path() / "cmdline").find(named) != std::string::npos) {
            kill(pid_t(std::stol(pid)), SIGKILL);
            return;
        }
    }
    throw std::runtime_error("server: no agent '" + name + "' to kill");
}

void ServerProcess::stop(milliseconds grace) {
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

void ServerProcess::check_alive() {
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

std::string ServerProcess::log_tail(std::size_t bytes) const {
    const std::string text = read_text(err_);
    return text.size() <= bytes ? text : "..." + text.substr(text.size() - bytes);
}

}  // namespace tessera::bench

namespace tessera::bench {

double ServerProcess::server_cpu_seconds() const {
    const auto stat = proc_stat(pid_);
    return stat ? stat->cpu_seconds : 0;
}

std::size_t ServerProcess::rss_bytes() const { return support::resident_bytes(pid_).value_or(0); }

double ServerProcess::agents_cpu_seconds() const {
    // Every process below the server: the agents and the render clients
    // each agent runs as a process of its own.
    std::map<pid_t, std::vector<pid_t>> children;
    std::map<pid_t, double> cpu;
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator("/proc", error)) {
        const std::string name = entry.path().filename().string();
        if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
        const auto pid = pid_t(std::stol(name));
        const auto stat = proc_stat(pid);
        if (!stat) continue;
        children[stat->parent].push_back(pid);
        cpu[pid] = stat->cpu_seconds;
    }
    double seconds = 0;
    std::vector<pid_t> below = children[pid_];
    while (!below.empty()) {
        const pid_t pid = below.back();
        below.pop_back();
        seconds += cpu[pid];
        const auto& next = children[pid];
        below.insert(below.end(), next.begin(), next.end());
    }
    return seconds;
}

}  // namespace tessera::bench
