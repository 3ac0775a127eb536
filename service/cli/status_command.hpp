// `tessera status --server tcp://HOST:PORT [--json]`: the server's agents
// and their pipes.
#pragma once

#include <iosfwd>
#include <string>

namespace tessera::cli {

struct StatusOptions {
    std::string server;
    bool json = false;
    int timeout_ms = 3000;
};

// Prints the status to `out`, or why there is none to `err`. Returns the
// process exit code.
int run_status(const StatusOptions& options, std::ostream& out, std::ostream& err);

}  // namespace tessera::cli
