#include "tessera/agent/render_client_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <thread>

#include "tessera/v1/agent.pb.h"

namespace tessera::agent {
namespace v1 = tessera::v1;

namespace {

// A launch carries the session's scene, inline where the request gave it
// so; a status a few endpoints and at most a reason.
constexpr std::uint32_t max_launch_bytes = 64u << 20;
constexpr std::uint32_t max_status_bytes = 1u << 20;
constexpr std::chrono::milliseconds poll_period{50};

std::string system_error(const std::string& what) { return what + ": " + std::strerror(errno); }

void write_all(int fd, const char* data, std::size_t size) {
    while (size > 0) {
        const ssize_t n = write(fd, data, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) throw std::runtime_error(system_error("render client pipe: write"));
        data += n;
        size -= std::size_t(n);
    }
}

void write_message(int fd, const google::protobuf::MessageLite& message) {
    const std::string body = message.SerializeAsString();
    const auto size = std::uint32_t(body.size());
    const char prefix[4] = {char(size & 0xff), char((size >> 8) & 0xff), char((size >> 16) & 0xff),
                            char((size >> 24) & 0xff)};
    write_all(fd, prefix, sizeof prefix);
    write_all(fd, body.data(), body.size());
}

// Takes one length-prefixed message off the front of `bytes`, if it holds
// a whole one. Throws std::runtime_error for one past `max` or unparsable.
bool take_message(std::string& bytes, google::protobuf::MessageLite& message, std::uint32_t max) {
    if (bytes.size() < 4) return false;
    const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
    const std::uint32_t size = p[0] | (p[1] << 8) | (p[2] << 16) | (std::uint32_t(p[3]) << 24);
    if (size > max) {
        throw std::runtime_error("render client pipe: a message of " + std::to_string(size) +
                                 " bytes, expected at most " + std::to_string(max));
    }
    if (bytes.size() < 4 + std::size_t(size)) return false;
    if (!message.ParseFromArray(bytes.data() + 4, int(size))) {
        throw std::runtime_error("render client pipe: a message that does not parse");
    }
    bytes.erase(0, 4 + std::size_t(size));
    return true;
}

// Reads one message from a blocking `fd`; false at its end.
bool read_message(int fd, google::protobuf::MessageLite& message, std::uint32_t max) {
    std::string bytes;
    char buffer[1 << 16];
    while (!take_message(bytes, message, max)) {
        const ssize_t n = read(fd, buffer, sizeof buffer);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw std::runtime_error(system_error("render client pipe: read"));
        if (n == 0) return false;
        bytes.append(buffer, std::size_t(n));
    }
    return true;
}

std::string how_it_ended(int status) {
    if (WIFSIGNALED(status)) {
        const int signal = WTERMSIG(status);
        return "killed by signal " + std::to_string(signal) + " (" + strsignal(signal) + ")";
    }
    return "exited with status " + std::to_string(WEXITSTATUS(status));
}

}  // namespace

RenderClientProcess::RenderClientProcess(const std::string& executable) {
    if (executable.empty()) {
        throw std::runtime_error("no render client executable to start the session's pipes in");
    }
    int in[2];
    int out[2];
    if (pipe2(in, O_CLOEXEC) != 0) throw std::runtime_error(system_error("render client: pipe"));
    if (pipe2(out, O_CLOEXEC) != 0) {
        close(in[0]);
        close(in[1]);
        throw std::runtime_error(system_error("render client: pipe"));
    }
    std::string path = executable;
    std::string level_option = "--log-level";
    // The agent's own level: its render clients log as it does.
    const auto level_name = spdlog::level::to_string_view(spdlog::get_level());
    std::string level(level_name.data(), level_name.size());
    std::string command = "render-client";
    char* argv[] = {path.data(), level_option.data(), level.data(), command.data(), nullptr};
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) {
        for (int fd : {in[0], in[1], out[0], out[1]}) close(fd);
        throw std::runtime_error(system_error("render client: fork"));
    }
    if (pid_ == 0) {
        // Only async-signal-safe calls between fork and exec.
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(1);
        dup2(in[0], STDIN_FILENO);
        dup2(out[1], STDOUT_FILENO);
        execv(argv[0], argv);
        _exit(127);
    }
    close(in[0]);
    close(out[1]);
    to_child_ = in[1];
    from_child_ = out[0];
    fcntl(from_child_, F_SETFL, fcntl(from_child_, F_GETFL) | O_NONBLOCK);
}

void RenderClientProcess::launch(const RenderClientOptions& options) {
    if (launched_) throw std::logic_error("render client process launched twice");
    if (to_child_ < 0) throw std::logic_error("render client process launched after its stop");
    launched_ = true;
    v1::RenderClientLaunch launch;
    launch.set_agent_name(options.agent_name);
    launch.set_backend(options.backend);
    launch.set_advertise_host(options.advertise_host);
    launch.set_shared_memory(options.shared_memory);
    *launch.mutable_start() = options.start;
    // A process that ended before it read its launch makes the write fail
    // with EPIPE, which state() then tells of; the SIGPIPE that comes with
    // it is held back and taken, so that it ends no process that did not
    // ignore it.
    sigset_t pipe_signal;
    sigset_t before;
    sigemptyset(&pipe_signal);
    sigaddset(&pipe_signal, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe_signal, &before);
    try {
        write_message(to_child_, launch);
    } catch (const std::exception& e) {
        spdlog::warn("render client of session {}: {}", options.start.session_id(), e.what());
        const timespec now{0, 0};
        while (sigtimedwait(&pipe_signal, nullptr, &now) == SIGPIPE) {
        }
    }
    pthread_sigmask(SIG_SETMASK, &before, nullptr);
}

RenderClientProcess::~RenderClientProcess() {
    // stopped() kills it once its grace ran out.
    stop();
    while (!stopped()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (to_child_ >= 0) close(to_child_);
    if (from_child_ >= 0) close(from_child_);
}

void RenderClientProcess::read_status() {
    char buffer[4096];
    for (;;) {
        const ssize_t n = read(from_child_, buffer, sizeof buffer);
        if (n > 0) {
            received_.append(buffer, std::size_t(n));
            continue;
        }
        if (n < 0 && errno == EINTR) continue;
        break;
    }
    try {
        v1::RenderClientStatus status;
        while (take_message(received_, status, max_status_bytes)) {
            if (status.state() == v1::RenderClientStatus::STATE_READY &&
                state_ == RenderClient::State::starting) {
                inbox_ = status.inbox();
                local_inbox_ = status.local_inbox();
                host_ = status.host();
                state_ = RenderClient::State::ready;
            } else if (status.state() == v1::RenderClientStatus::STATE_FAILED) {
                failure_ = status.failure();
                state_ = RenderClient::State::failed;
            }
        }
    } catch (const std::exception& e) {
        // Not what a render client writes: it is ended as one that failed.
        failure_ = e.what();
        state_ = RenderClient::State::failed;
        kill(pid_, SIGKILL);
    }
}

void RenderClientProcess::reap(bool wait) {
    if (ended_) return;
    int status = 0;
    const pid_t done = waitpid(pid_, &status, wait ? 0 : WNOHANG);
    if (done != pid_) return;
    ended_ = true;
    if (stop_asked_ != std::chrono::steady_clock::time_point{}) return;
    read_status();
    if (state_ == RenderClient::State::failed) return;
    // It ended unasked and without saying why.
    crashed_ = true;
    failure_ = "its render client process " + how_it_ended(status);
    state_ = RenderClient::State::failed;
}

RenderClient::State RenderClientProcess::state() {
    if (!ended_) {
        read_status();
        reap(false);
    }
    return state_;
}

void RenderClientProcess::stop() {
    if (stop_asked_ != std::chrono::steady_clock::time_point{}) return;
    stop_asked_ = std::chrono::steady_clock::now();
    close(to_child_);
    to_child_ = -1;
}

bool RenderClientProcess::stopped() {
    reap(false);
    if (!ended_ && stop_asked_ != std::chrono::steady_clock::time_point{} &&
        std::chrono::steady_clock::now() - stop_asked_ > grace) {
        spdlog::warn("render client process {} did not stop within {} s; killed", pid_,
                     grace.count());
        kill(pid_, SIGKILL);
        reap(true);
    }
    return ended_;
}

int serve_render_client(int in, int out) {
    v1::RenderClientLaunch launch;
    try {
        // Closed before any launch: a spare the agent no longer needs.
        if (!read_message(in, launch, max_launch_bytes)) return 0;
    } catch (const std::exception& e) {
        spdlog::error("render client: {}", e.what());
        return 2;
    }
    const std::string session = launch.start().session_id();
    RenderClientOptions options;
    options.agent_name = launch.agent_name();
    options.backend = launch.backend();
    options.advertise_host = launch.advertise_host();
    options.shared_memory = launch.shared_memory();
    options.start = launch.start();
    auto say = [&](v1::RenderClientStatus::State state, const std::string& failure = {},
                   const RenderClient* client = nullptr) {
        v1::RenderClientStatus status;
        status.set_state(state);
        status.set_failure(failure);
        if (client) {
            status.set_inbox(client->inbox());
            status.set_local_inbox(client->local_inbox());
            status.set_host(client->host());
        }
        write_message(out, status);
    };
    try {
        std::unique_ptr<RenderClient> client;
        try {
            client = std::make_unique<RenderClient>(std::move(options));
        } catch (const std::exception& e) {
            say(v1::RenderClientStatus::STATE_FAILED, e.what());
            return 1;
        }
        bool announced = false;
        for (;;) {
            // The agent writes nothing after the launch: its input readable
            // is its end, the agent stopping it or gone.
            pollfd wanted{in, POLLIN, 0};
            if (poll(&wanted, 1, int(poll_period.count())) > 0) break;
            const auto state = client->state();
            if (state == RenderClient::State::ready && !announced) {
                say(v1::RenderClientStatus::STATE_READY, {}, client.get());
                announced = true;
            }
            if (state == RenderClient::State::failed) {
                say(v1::RenderClientStatus::STATE_FAILED, client->failure());
                return 1;
            }
        }
        client->stop("the agent stopped it");
        while (!client->stopped()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    } catch (const std::exception& e) {
        // The agent is gone or wrote what it does not write.
        spdlog::error("render client of session {}: {}", session, e.what());
        return 1;
    }
    return 0;
}

}  // namespace tessera::agent
