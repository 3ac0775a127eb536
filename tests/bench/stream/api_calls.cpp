#include "api_calls.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "tessera/server/http_client.hpp"

namespace tessera::bench {

ApiCalls::ApiCalls(unsigned short port, std::string token, std::string session,
                   std::chrono::milliseconds period)
    : port_(port),
      token_(std::move(token)),
      session_(std::move(session)),
      period_(period),
      thread_([this] { run(); }) {}

ApiCalls::~ApiCalls() {
    stopping_ = true;
    thread_.join();
}

ApiCalls::Taken ApiCalls::take() {
    std::lock_guard lock(mutex_);
    return std::exchange(taken_, {});
}

void ApiCalls::run() {
    using Clock = std::chrono::steady_clock;
    const std::vector<std::string> targets{"/v1/sessions/" + session_, "/v1/sessions",
                                           "/v1/sessions/" + session_ + "/stats"};
    std::unique_ptr<server::HttpClient> client;
    auto next = Clock::now();
    for (std::size_t call = 0; !stopping_; ++call) {
        const std::string& target = targets[call % targets.size()];
        const auto start = Clock::now();
        std::string failure;
        try {
            if (!client) {
                client = std::make_unique<server::HttpClient>("127.0.0.1", port_);
                client->set_bearer(token_);
            }
            const auto response = client->send("GET", target);
            if (response.status != 200) {
                failure =
                    fmt::format("status {}: {}", response.status, response.body.substr(0, 200));
            }
        } catch (const std::exception& e) {
            // A new connection for the next call.
            client.reset();
            failure = e.what();
        }
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
        {
            std::lock_guard lock(mutex_);
            taken_.milliseconds.push_back(ms);
            if (!failure.empty()) taken_.failures.push_back(target + ": " + failure);
        }
        next += period_;
        // Late after a slow call: the next goes at once, without catching up.
        next = std::max(next, Clock::now());
        while (!stopping_ && Clock::now() < next) {
            std::this_thread::sleep_for(
                std::min<Clock::duration>(next - Clock::now(), std::chrono::milliseconds(20)));
        }
    }
}

double percentile(std::vector<double> values, double fraction) {
    if (values.empty()) return 0;
    std::sort(values.begin(), values.end());
    const auto rank = static_cast<std::size_t>(std::ceil(fraction * double(values.size())));
    return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

}  // namespace tessera::bench
