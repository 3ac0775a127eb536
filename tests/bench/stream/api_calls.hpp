// An API client beside the viewers: on its own keep-alive connection it
// calls GET /v1/sessions/{id}, GET /v1/sessions and
// GET /v1/sessions/{id}/stats in turn, one call every period, and keeps
// each call's latency.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace tessera::bench {

class ApiCalls {
public:
    ApiCalls(unsigned short port, std::string token, std::string session,
             std::chrono::milliseconds period);
    // Stops after the call under way.
    ~ApiCalls();
    ApiCalls(const ApiCalls&) = delete;
    ApiCalls& operator=(const ApiCalls&) = delete;

    // The latencies (milliseconds) of the calls since the last take, and
    // "target: what" for each call that failed meanwhile.
    struct Taken {
        std::vector<double> milliseconds;
        std::vector<std::string> failures;
    };
    Taken take();

private:
    void run();

    const unsigned short port_;
    const std::string token_;
    const std::string session_;
    const std::chrono::milliseconds period_;
    std::atomic<bool> stopping_{false};
    std::mutex mutex_;
    Taken taken_;
    std::thread thread_;
};

// The value at `fraction` (0 to 1) of `values` by the nearest rank; 0 for
// none.
double percentile(std::vector<double> values, double fraction);

}  // namespace tessera::bench
