#include <charconv>
#include <string>

#include "codecs/codec_kinds.hpp"
#include "tessera/composite/codec.hpp"

namespace tessera::composite {

namespace {

[[noreturn]] void spec_fail(std::string_view text, const std::string& message) {
    codec_fail("codec spec", "parse", "\"" + std::string(text) + "\": " + message);
}

int parse_int(std::string_view whole, std::string_view digits, std::string_view what) {
    int value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (digits.empty() || ec != std::errc{} || end != digits.data() + digits.size()) {
        spec_fail(whole, std::string(what) + " \"" + std::string(digits) + "\" is not a number");
    }
    return value;
}

// One codec without the depth stage: "raw", "rle", "lz4", "zstd:L", "jpeg:Q".
CodecSpec parse_plain(std::string_view whole, std::string_view text) {
    const auto colon = text.find(':');
    const std::string_view kind = text.substr(0, colon);
    const bool has_setting = colon != std::string_view::npos;
    const std::string_view setting = has_setting ? text.substr(colon + 1) : std::string_view{};
    CodecSpec spec;
    if (kind == "raw" || kind == "rle" || kind == "lz4") {
        if (has_setting) {
            spec_fail(whole, std::string(kind) +
                                 " takes no setting, got \":" + std::string(setting) + "\"");
        }
        spec.kind =
            kind == "raw" ? CodecKind::raw : (kind == "rle" ? CodecKind::rle : CodecKind::lz4);
    } else if (kind == "zstd") {
        if (!has_setting) spec_fail(whole, "zstd needs its level, expected e.g. \"zstd:3\"");
        spec.kind = CodecKind::zstd;
        spec.level = parse_int(whole, setting, "zstd level");
    } else if (kind == "jpeg") {
        if (!has_setting) spec_fail(whole, "jpeg needs its quality, expected e.g. \"jpeg:90\"");
        spec.kind = CodecKind::jpeg;
        spec.quality = parse_int(whole, setting, "jpeg quality");
    } else {
        spec_fail(whole, "unknown codec \"" + std::string(kind) +
                             "\", expected raw, rle, lz4, zstd:L, jpeg:Q or depthB+codec");
    }
    return spec;
}

}  // namespace

std::string_view to_string(CodecKind kind) {
    switch (kind) {
        case CodecKind::raw:
            return "raw";
        case CodecKind::rle:
            return "rle";
        case CodecKind::lz4:
            return "lz4";
        case CodecKind::zstd:
            return "zstd";
        case CodecKind::jpeg:
            return "jpeg";
        case CodecKind::depth:
            return "depth";
    }
    return "unknown";
}

CodecSpec parse_codec_spec(std::string_view text) {
    if (!text.starts_with("depth")) {
        return parse_plain(text, text);
    }
    const auto plus = text.find('+');
    if (plus == std::string_view::npos) {
        spec_fail(text, "depth needs the codec that follows it, expected e.g. \"depth16+lz4\"");
    }
    CodecSpec then = parse_plain(text, text.substr(plus + 1));
    CodecSpec spec{.kind = CodecKind::depth,
                   .level = then.level,
                   .bits = parse_int(text, text.substr(5, plus - 5), "depth bits"),
                   .then = then.kind};
    return spec;
}

std::string to_string(const CodecSpec& spec) {
    switch (spec.kind) {
        case CodecKind::zstd:
            return "zstd:" + std::to_string(spec.level);
        case CodecKind::jpeg:
            return "jpeg:" + std::to_string(spec.quality);
        case CodecKind::depth:
            return "depth" + std::to_string(spec.bits) + "+" +
                   to_string(CodecSpec{.kind = spec.then, .level = spec.level});
        default:
            return std::string(to_string(spec.kind));
    }
}

}  // namespace tessera::composite
