// A process's resident memory (VmRSS of /proc/PID/status): one reading for
// the tests that assert a bound on it and the benches that print it.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

namespace tessera::support {

// Nothing once the process is gone (or /proc says no VmRSS).
inline std::optional<std::size_t> resident_bytes(pid_t pid) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("VmRSS:", 0) == 0) {
            std::istringstream fields(line.substr(6));
            std::size_t kib = 0;
            fields >> kib;
            return kib * 1024;
        }
    }
    return std::nullopt;
}

}  // namespace tessera::support
