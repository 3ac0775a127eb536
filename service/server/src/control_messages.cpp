#include <fmt/format.h>
#include <google/protobuf/util/time_util.h>

#include <regex>
#include <stdexcept>

#include "control_impl.hpp"

namespace tessera::server {
namespace {
namespace pbu = google::protobuf::util;
}  // namespace

v1::RefusalCode refusal_code(Refusal refusal) {
    switch (refusal) {
        case Refusal::invalid_registration:
            return v1::REFUSAL_CODE_INVALID_REGISTRATION;
        case Refusal::name_taken:
            return v1::REFUSAL_CODE_NAME_TAKEN;
        case Refusal::unknown_agent:
            return v1::REFUSAL_CODE_UNKNOWN_AGENT;
        case Refusal::pipe_taken:
            return v1::REFUSAL_CODE_UNSPECIFIED;
    }
    return v1::REFUSAL_CODE_UNSPECIFIED;
}

std::string host_of(const std::string& endpoint) {
    const auto scheme = endpoint.find("://");
    const auto colon = endpoint.rfind(':');
    if (scheme == std::string::npos || colon == std::string::npos || colon <= scheme + 3) {
        return {};
    }
    return endpoint.substr(scheme + 3, colon - scheme - 3);
}

core::Camera to_camera(const v1::CameraSpec& spec) {
    core::Camera camera;
    for (auto [to, from] : {std::pair{&camera.position, &spec.position()},
                            std::pair{&camera.focal_point, &spec.focal_point()},
                            std::pair{&camera.view_up, &spec.view_up()}}) {
        *to = {from->x(), from->y(), from->z()};
    }
    return camera;
}

v1::CameraSpec to_spec(const core::Camera& camera) {
    v1::CameraSpec spec;
    for (auto [to, from] : {std::pair{spec.mutable_position(), &camera.position},
                            std::pair{spec.mutable_focal_point(), &camera.focal_point},
                            std::pair{spec.mutable_view_up(), &camera.view_up}}) {
        to->set_x(from->x);
        to->set_y(from->y);
        to->set_z(from->z);
    }
    return spec;
}

namespace {

// The one table of Lend and its wire values.
constexpr std::pair<Lend, v1::Lend> lend_values[] = {
    {Lend::none, v1::LEND_NONE},
    {Lend::until_needed, v1::LEND_UNTIL_NEEDED},
    {Lend::never_mind, v1::LEND_NEVER_MIND},
};

}  // namespace

Lend to_lend(v1::Lend lend) {
    if (lend == v1::LEND_UNSPECIFIED) return Lend::none;
    for (const auto& [ours, wire] : lend_values) {
        if (wire == lend) return ours;
    }
    throw FieldError(fmt::format("lend {}: expected LEND_NONE, LEND_UNTIL_NEEDED or "
                                 "LEND_NEVER_MIND",
                                 static_cast<int>(lend)),
                     "lend");
}

v1::Lend to_wire(Lend lend) {
    for (const auto& [ours, wire] : lend_values) {
        if (ours == lend) return wire;
    }
    throw std::logic_error("a Lend without a wire value");
}

bool plain_name(const std::string& name) {
    static const std::regex plain(R"([A-Za-z0-9][A-Za-z0-9_.-]{0,63})");
    return std::regex_match(name, plain);
}

std::string utf8(const std::string& text) {
    std::string out;
    out.reserve(text.size());
    for (std::size_t i = 0; i < text.size();) {
        const auto c = static_cast<unsigned char>(text[i]);
        const std::size_t n = c < 0x80           ? 1
                              : (c >> 5) == 0x6  ? 2
                              : (c >> 4) == 0xe  ? 3
                              : (c >> 3) == 0x1e ? 4
                                                 : 0;
        bool valid = n > 0 && i + n <= text.size();
        for (std::size_t k = 1; valid && k < n; ++k) {
            valid = (static_cast<unsigned char>(text[i + k]) >> 6) == 0x2;
        }
        if (valid && n == 3) {
            // No UTF-16 surrogates in UTF-8.
            const auto c1 = static_cast<unsigned char>(text[i + 1]);
            valid = !(c == 0xed && c1 >= 0xa0);
        }
        if (valid) {
            out.append(text, i, n);
            i += n;
        } else {
            out += '?';
            ++i;
        }
    }
    return out;
}

transport::JoinKeys join_keys_of(const std::string& token) {
    if (token.empty()) {
        throw std::invalid_argument("control server: no join token: agents could not join");
    }
    return transport::join_keys(token);
}

bool is_agent_message(const v1::AgentMessage& message) {
    switch (message.body_case()) {
        case v1::AgentMessage::kRegistration:
        case v1::AgentMessage::kHeartbeat:
        case v1::AgentMessage::kLeave:
        case v1::AgentMessage::kSessionStarted:
        case v1::AgentMessage::kSessionFailed:
            return true;
        default:
            return false;
    }
}

}  // namespace tessera::server
