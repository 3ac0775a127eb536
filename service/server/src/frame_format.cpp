#include "tessera/server/frame_format.hpp"

#include <regex>
#include <stdexcept>

namespace tessera::server {

FrameFormat FrameFormat::parse(const std::string& text) {
    static const std::regex form(R"((png|jpeg(?::(\d{1,3}))?)(/2)?)");
    std::smatch m;
    FrameFormat out;
    if (!std::regex_match(text, m, form)) {
        throw std::invalid_argument("format \"" + text +
                                    "\": expected png or jpeg:QUALITY, either with /2 for half");
    }
    out.jpeg = m[1].str() != "png";
    if (m[2].matched) out.quality = std::stoi(m[2].str());
    if (out.quality < 1 || out.quality > 100) {
        throw std::invalid_argument("format \"" + text + "\": quality from 1 to 100");
    }
    out.half = m[3].matched;
    return out;
}

std::string FrameFormat::text() const {
    return (jpeg ? "jpeg:" + std::to_string(quality) : std::string("png")) + (half ? "/2" : "");
}

}  // namespace tessera::server
