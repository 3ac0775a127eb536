// libFuzzer entry point for the HTTP API's request binding: a real
// control server on its own thread and the real routes, given requests
// whose method, target, Authorization header and body come from the input
// (its first three lines, then the rest). Every answer must be an HTTP
// status with, for an error, the API's JSON error body; a crash, a hang or
// an abort is a finding.
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <thread>

#include "tessera/server/control_server.hpp"
#include "tessera/server/credentials.hpp"
#include "tessera/server/http_routes.hpp"

namespace {

using namespace tessera::server;

// The server the harness speaks to, for the whole run.
class Serving {
public:
    Serving() : control_(options()) {
        loop_ = std::thread([this] { control_.run([this] { return !stop_.load(); }); });
        RoutesOptions o;
        o.control = control_.operator_link();
        o.keys = control_.keys();
        o.configs = std::string(TESSERA_SOURCE_DIR) + "/configs";
        o.control_timeout = std::chrono::milliseconds(2000);
        // A request may not wait long: a run is thousands of them.
        o.max_frame_wait = std::chrono::milliseconds(50);
        routes_ = std::make_unique<Routes>(o, counters_);
    }
    ~Serving() {
        routes_->shutdown();
        stop_.store(true);
        loop_.join();
    }
    const Routes& routes() const { return *routes_; }

private:
    static ControlServerOptions options() {
        ControlServerOptions o;
        o.admin_token_hash = key_hash("fuzz-admin-token");
        o.join_token = "fuzz-join-token";
        return o;
    }
    ControlServer control_;
    std::atomic<bool> stop_{false};
    std::thread loop_;
    ApiCounters counters_;
    std::unique_ptr<Routes> routes_;
};

// The input's next line; the rest stays in `text`.
std::string line(std::string_view& text) {
    const auto end = text.find('\n');
    std::string out(text.substr(0, end));
    text.remove_prefix(end == std::string_view::npos ? text.size() : end + 1);
    return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static Serving serving;
    std::string_view text(reinterpret_cast<const char*>(data), size);
    HttpRequest request;
    request.method = line(text);
    request.target = line(text);
    request.authorization = line(text);
    request.body = std::string(text);
    const HttpResponse response = serving.routes().handle(request, {});
    if (response.status < 100 || response.status > 599) std::abort();
    if (response.status >= 400) {
        const auto body = nlohmann::json::parse(response.body, nullptr, false);
        if (body.is_discarded() || !body.contains("code") || !body.contains("message")) {
            std::abort();
        }
    }
    return 0;
}
