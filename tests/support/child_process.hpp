// A child process started for a test or a benchmark: its output in files,
// and stopped when the process that started it dies, however that dies.
#pragma once

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace tessera::support {

// Starts `argv` with its output in `out` and `err`; `on_parent_death` is
// sent to it when this process dies. Throws std::runtime_error when fork
// fails; an exec failure shows as exit status 127.
inline pid_t spawn(std::vector<std::string> argv, const std::filesystem::path& out,
                   const std::filesystem::path& err, int on_parent_death) {
    std::vector<char*> args;
    for (auto& arg : argv) args.push_back(arg.data());
    args.push_back(nullptr);
    const std::string out_path = out.string(), err_path = err.string();
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(argv.front() + ": fork: " + std::strerror(errno));
    if (pid == 0) {
        // Only async-signal-safe calls between fork and exec.
        prctl(PR_SET_PDEATHSIG, on_parent_death);
        if (getppid() != parent) _exit(1);
        const int out_fd = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int err_fd = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (out_fd < 0 || err_fd < 0) _exit(126);
        dup2(out_fd, STDOUT_FILENO);
        dup2(err_fd, STDERR_FILENO);
        if (out_fd > STDERR_FILENO) close(out_fd);
        if (err_fd > STDERR_FILENO) close(err_fd);
        execv(args[0], args.data());
        _exit(127);
    }
    return pid;
}

}  // namespace tessera::support
