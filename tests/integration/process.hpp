// A child process of a test: started with its output in files, killed
// (SIGKILL) and reaped when the object goes away, whatever the test did,
// and stopped (SIGTERM) when the test's process dies without that.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace tessera::integration {

class Process {
public:
    // Throws std::runtime_error when fork fails; an exec failure shows as
    // exit status 127.
    Process(std::vector<std::string> argv, const std::filesystem::path& out,
            const std::filesystem::path& err);
    ~Process();
    Process(const Process&) = delete;
    Process& operator=(const Process&) = delete;

    pid_t pid() const { return pid_; }
    void signal(int number) const;
    // The wait status once it exited, or nothing after `timeout`.
    std::optional<int> wait_for_exit(std::chrono::milliseconds timeout);

private:
    pid_t pid_ = -1;
    std::optional<int> status_;
};

// A file's whole text (empty when it does not exist yet).
std::string read_text(const std::filesystem::path& path);

// A folder for one test's files, made empty.
std::filesystem::path test_folder();

// Polls `done` every 50 ms; false when `timeout` passed first.
bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout);

// A loopback TCP port free now, for a server that must come back on the
// same one.
int free_port();

// The children of a process, from every one of its threads' children
// lists, oldest (lowest id) first.
std::vector<pid_t> children_of(pid_t pid);

// A process's resident memory, from /proc/PID/status; fails the test
// (ADD_FAILURE) and returns 0 when it says none.
std::size_t rss_bytes(pid_t pid);

}  // namespace tessera::integration
