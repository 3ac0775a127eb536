#include "view_message.hpp"

#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace tessera::cli {
namespace {

using json = nlohmann::json;

[[noreturn]] void refuse(const std::string& why) {
    throw std::invalid_argument("frame message: " + why);
}

int side(const json& header, const char* key) {
    const auto it = header.find(key);
    if (it == header.end() || !it->is_number_unsigned() || it->get<std::uint64_t>() < 1 ||
        it->get<std::uint64_t>() > std::uint64_t(std::numeric_limits<int>::max())) {
        refuse(std::string("header.") + key + ": got " +
               (it == header.end() ? "none" : it->dump()) + ", expected a positive integer");
    }
    return static_cast<int>(it->get<std::uint64_t>());
}

}  // namespace

std::string_view format_name(ImageFormat format) {
    return format == ImageFormat::png ? "png" : "jpeg";
}

FrameMessage parse_frame_message(std::string_view bytes) {
    if (bytes.size() < 4) {
        refuse("got " + std::to_string(bytes.size()) +
               " bytes, expected at least 4 (the header's length)");
    }
    std::size_t n = 0;
    for (int i = 0; i < 4; ++i) n = n << 8 | static_cast<unsigned char>(bytes[std::size_t(i)]);
    if (n > bytes.size() - 4) {
        refuse("header length " + std::to_string(n) + " but only " +
               std::to_string(bytes.size() - 4) + " bytes follow");
    }
    json header;
    try {
        header = json::parse(bytes.substr(4, n));
    } catch (const json::parse_error& e) {
        refuse(std::string("header: not JSON: ") + e.what());
    }
    if (!header.is_object()) refuse("header: got " + header.dump() + ", expected an object");

    FrameMessage out;
    const auto frame = header.find("frame");
    if (frame == header.end() || !frame->is_number_unsigned()) {
        refuse("header.frame: got " + (frame == header.end() ? "none" : frame->dump()) +
               ", expected a frame number");
    }
    out.header.frame = frame->get<std::uint64_t>();
    out.header.width = side(header, "width");
    out.header.height = side(header, "height");
    const auto format = header.find("format");
    if (format != header.end() && *format == "jpeg") {
        out.header.format = ImageFormat::jpeg;
    } else if (format != header.end() && *format == "png") {
        out.header.format = ImageFormat::png;
    } else {
        refuse("header.format: got " + (format == header.end() ? "none" : format->dump()) +
               ", expected \"jpeg\" or \"png\"");
    }
    const auto still = header.find("still");
    if (still != header.end() && !still->is_boolean()) {
        refuse("header.still: got " + still->dump() + ", expected true or false");
    }
    out.header.still = still != header.end() && still->get<bool>();
    out.image = bytes.substr(4 + n);
    if (out.image.empty()) refuse("frame " + std::to_string(out.header.frame) + ": no image");
    return out;
}

std::string ack_message(std::uint64_t frame) { return json{{"ack", frame}}.dump(); }

std::string quality_message(const std::optional<std::string>& interactive,
                            const std::optional<std::string>& still) {
    json quality = json::object();
    if (interactive) quality["interactive"] = *interactive;
    if (still) quality["still"] = *still;
    if (quality.empty()) return {};
    return json{{"quality", quality}}.dump();
}

}  // namespace tessera::cli
