// What the reservation tests share: a real server (on a data folder and
// workers port of its own, so that a test may kill it and start another
// on the same state), agents joined by hand (synthetic backend), and the
// calls of two applications on the HTTP API.
#pragma once

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "process.hpp"
#include "recovery_client.hpp"
#include "session_client.hpp"
#include "tessera/server/http_client.hpp"
#include "test_server.hpp"

namespace tessera::integration {

// A reservation's window starts this far ahead, on a whole second: time
// enough for the other application's session to be running on its pipes.
constexpr std::chrono::seconds lead{4};

class ReservationFixture : public ::testing::Test {
protected:
    explicit ReservationFixture(std::vector<std::string> flags = {})
        : folder_(test_folder()), flags_(std::move(flags)) {
        flags_.insert(flags_.end(), {"--data", (folder_ / "data").string(), "--workers",
                                     "tcp://127.0.0.1:" + std::to_string(free_port())});
        start_server();
    }

    // A server on the same data folder and workers port, after the last
    // one (killed, or stopped) is gone: the agents register with it.
    void start_server() {
        server_.reset();
        server_ = std::make_unique<TestServer>(folder_, with_tokens(flags_),
                                               "server" + std::to_string(++starts_));
    }

    // Agents `names` (a and b unless told), one pipe each, joined in
    // order so that placement takes the first first.
    void join_agents(const std::vector<std::string>& names = {"a", "b"}) {
        for (const auto& name : names) {
            agents_.push_back(join(*server_, folder_, name));
            const int joined = static_cast<int>(agents_.size());
            ASSERT_TRUE(wait_until([&] { return alive(*server_) == joined; }, startup))
                << server_->log();
        }
    }

    // `method target` on the HTTP API with `key`.
    server::HttpResponse send(const std::string& key, const std::string& method,
                              const std::string& target, const std::string& body = {}) {
        server::HttpClient client("127.0.0.1", server_->port(), std::chrono::milliseconds(10000));
        client.set_bearer(key);
        return client.send(method, target, body);
    }

    std::string application(const std::string& name) {
        const auto created =
            send(admin_token, "POST", "/v1/applications", nlohmann::json{{"name", name}}.dump());
        EXPECT_EQ(created.status, 201) << created.body;
        return nlohmann::json::parse(created.body).value("api_key", "");
    }

    // The server killed (SIGKILL), and gone.
    void kill_server() {
        server_->kill(SIGKILL);
        ASSERT_TRUE(server_->wait_for_exit(std::chrono::milliseconds(10000)));
    }
    // start_server, and every agent joined before registered with it.
    void start_server_for_agents() {
        start_server();
        const int joined = static_cast<int>(agents_.size());
        ASSERT_TRUE(wait_until([&] { return alive(*server_) == joined; }, startup))
            << server_->log();
    }

    // POST /v1/sessions of a continuous session of `config`, on
    // `reservation` where one is named.
    server::HttpResponse create(const std::string& key, const std::string& config,
                                const std::string& reservation = {}) {
        nlohmann::json body{{"config", config},
                            {"scene", "sphere"},
                            {"width", 160},
                            {"height", 128},
                            {"continuous", true}};
        if (!reservation.empty()) body["reservation"] = reservation;
        return send(key, "POST", "/v1/sessions", body.dump());
    }

    // A running continuous session of `key`'s application; its id.
    std::string open(const std::string& key, const std::string& config,
                     const std::string& reservation = {}) {
        const auto created = create(key, config, reservation);
        EXPECT_EQ(created.status, 201) << created.body << server_->log();
        const std::string id = nlohmann::json::parse(created.body).value("id", "");
        EXPECT_TRUE(wait_until([&] { return state(key, id) == "running"; }, startup))
            << server_->log();
        return id;
    }

    nlohmann::json session(const std::string& key, const std::string& id) {
        const auto got = send(key, "GET", "/v1/sessions/" + id);
        return got.status == 200 ? nlohmann::json::parse(got.body) : nlohmann::json::object();
    }
    std::string state(const std::string& key, const std::string& id) {
        return session(key, id).value("state", "");
    }

    // A reservation of `key`'s application from `start` for an hour: its id.
    std::string reserve(const std::string& key, nlohmann::json what,
                        std::chrono::system_clock::time_point start) {
        return reservation(key, std::move(what), start).value("id", "");
    }
    // The same, to `end` (unset: an hour on), the reservation as its
    // creation answers it.
    nlohmann::json reservation(const std::string& key, nlohmann::json what,
                               std::chrono::system_clock::time_point start,
                               std::optional<std::chrono::system_clock::time_point> end = {}) {
        what["start"] = rfc3339(start);
        what["end"] = rfc3339(end.value_or(start + std::chrono::hours(1)));
        const auto created = send(key, "POST", "/v1/reservations", what.dump());
        EXPECT_EQ(created.status, 201) << created.body;
        return created.status == 201 ? nlohmann::json::parse(created.body)
                                     : nlohmann::json::object();
    }

    static std::string rfc3339(std::chrono::system_clock::time_point time) {
        return fmt::format("{:%FT%TZ}", std::chrono::floor<std::chrono::seconds>(time));
    }

    static std::chrono::system_clock::time_point ahead() {
        return std::chrono::ceil<std::chrono::seconds>(std::chrono::system_clock::now() + lead);
    }

    std::filesystem::path folder_;
    std::vector<std::string> flags_;
    int starts_ = 0;
    std::unique_ptr<TestServer> server_;
    std::vector<std::unique_ptr<Process>> agents_;
};

}  // namespace tessera::integration
