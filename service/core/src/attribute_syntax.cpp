#include "attribute_syntax.hpp"

#include "tessera/core/config_error.hpp"

namespace tessera::core::detail {

namespace attribute_names {

const Keywords global_attributes = {"EQ_CONNECTION_SATTR_HOSTNAME",
                                    "EQ_CONNECTION_SATTR_LAUNCH_COMMAND",
                                    "EQ_CONNECTION_CATTR_LAUNCH_COMMAND_QUOTE",
                                    "EQ_CONNECTION_IATTR_LAUNCH_TIMEOUT",
                                    "EQ_CONNECTION_IATTR_TYPE",
                                    "EQ_CONNECTION_IATTR_TCPIP_PORT",
                                    "EQ_CONNECTION_IATTR_PORT",
                                    "EQ_CONNECTION_SATTR_PIPE_FILENAME",
                                    "EQ_CONNECTION_SATTR_FILENAME",
                                    "EQ_CONNECTION_IATTR_BANDWIDTH",
                                    "EQ_CONFIG_FATTR_EYE_BASE",
                                    "EQ_CONFIG_IATTR_ROBUSTNESS",
                                    "EQ_NODE_SATTR_LAUNCH_COMMAND",
                                    "EQ_NODE_CATTR_LAUNCH_COMMAND_QUOTE",
                                    "EQ_NODE_IATTR_THREAD_MODEL",
                                    "EQ_NODE_IATTR_HINT_AFFINITY",
                                    "EQ_NODE_IATTR_LAUNCH_TIMEOUT",
                                    "EQ_NODE_IATTR_HINT_STATISTICS",
                                    "EQ_PIPE_IATTR_HINT_THREAD",
                                    "EQ_PIPE_IATTR_HINT_AFFINITY",
                                    "EQ_PIPE_IATTR_HINT_CUDA_GL_INTEROP",
                                    "EQ_VIEW_SATTR_DISPLAYCLUSTER",
                                    "EQ_WINDOW_IATTR_HINT_CORE_PROFILE",
                                    "EQ_WINDOW_IATTR_HINT_OPENGL_MAJOR",
                                    "EQ_WINDOW_IATTR_HINT_OPENGL_MINOR",
                                    "EQ_WINDOW_IATTR_HINT_STEREO",
                                    "EQ_WINDOW_IATTR_HINT_DOUBLEBUFFER",
                                    "EQ_WINDOW_IATTR_HINT_FULLSCREEN",
                                    "EQ_WINDOW_IATTR_HINT_DECORATION",
                                    "EQ_WINDOW_IATTR_HINT_SWAPSYNC",
                                    "EQ_WINDOW_IATTR_HINT_DRAWABLE",
                                    "EQ_WINDOW_IATTR_HINT_STATISTICS",
                                    "EQ_WINDOW_IATTR_HINT_SCREENSAVER",
                                    "EQ_WINDOW_IATTR_HINT_GRAB_POINTER",
                                    "EQ_WINDOW_IATTR_PLANES_COLOR",
                                    "EQ_WINDOW_IATTR_PLANES_ALPHA",
                                    "EQ_WINDOW_IATTR_PLANES_DEPTH",
                                    "EQ_WINDOW_IATTR_PLANES_STENCIL",
                                    "EQ_WINDOW_IATTR_PLANES_ACCUM",
                                    "EQ_WINDOW_IATTR_PLANES_ACCUM_ALPHA",
                                    "EQ_WINDOW_IATTR_PLANES_SAMPLES",
                                    "EQ_CHANNEL_IATTR_HINT_STATISTICS",
                                    "EQ_CHANNEL_IATTR_HINT_SENDTOKEN",
                                    "EQ_CHANNEL_SATTR_DUMP_IMAGE",
                                    "EQ_COMPOUND_IATTR_STEREO_MODE",
                                    "EQ_COMPOUND_IATTR_STEREO_ANAGLYPH_LEFT_MASK",
                                    "EQ_COMPOUND_IATTR_STEREO_ANAGLYPH_RIGHT_MASK",
                                    "EQ_COMPOUND_IATTR_UPDATE_FOV"};
const Keywords config_attributes = {"eye_base", "robustness"};
const Keywords node_attributes = {"thread_model",   "launch_command", "launch_command_quote",
                                  "launch_timeout", "hint_affinity",  "hint_statistics"};
const Keywords pipe_attributes = {"hint_thread", "hint_affinity", "hint_cuda_GL_interop"};
const Keywords window_attributes = {
    "hint_stereo",       "hint_doublebuffer",  "hint_fullscreen",   "hint_decoration",
    "hint_swapsync",     "hint_drawable",      "hint_statistics",   "hint_screensaver",
    "hint_grab_pointer", "hint_core_profile",  "hint_opengl_major", "hint_opengl_minor",
    "planes_color",      "planes_alpha",       "planes_depth",      "planes_stencil",
    "planes_accum",      "planes_accum_alpha", "planes_samples"};
const Keywords channel_attributes = {"hint_statistics", "hint_sendtoken", "dump_image"};
const Keywords view_attributes = {"deflect_host", "displaycluster"};
const Keywords compound_attributes = {"stereo_mode", "stereo_anaglyph_left_mask",
                                      "stereo_anaglyph_right_mask", "update_FOV"};
const Keywords connection_attributes = {"type",     "hostname",  "interface",  "port",
                                        "filename", "bandwidth", "TCPIP_port", "PIPE_filename"};
const Keywords observer_attributes = {"eye_base",      "eye_left",       "eye_right",
                                      "eye_cyclop",    "focus_distance", "focus_mode",
                                      "opencv_camera", "vrpn_tracker"};
const Keywords load_equalizer_attributes = {"boundary", "resistance", "assemble_only_limit"};
const Keywords tile_equalizer_attributes = {"name", "size"};

}  // namespace attribute_names

namespace {

std::string quote(std::string_view text, char mark) {
    std::string out(1, mark);
    for (char c : text) {
        if (c == mark || c == '\\') out += '\\';
        out += c;
    }
    out += mark;
    return out;
}

}  // namespace

std::optional<std::string> read_attribute_value(const std::vector<Token>& tokens,
                                                std::size_t& pos) {
    using Kind = Token::Kind;
    const Token& token = tokens[pos];
    switch (token.kind) {
        case Kind::string:
            ++pos;
            return quote(token.text, '"');
        case Kind::character:
            ++pos;
            return quote(token.text, '\'');
        case Kind::number:
        case Kind::word:
            ++pos;
            return token.text;
        case Kind::open_bracket: {
            std::size_t at = pos + 1;
            std::string list = "[";
            for (;; ++at) {
                const Token& item = tokens[at];
                if (item.kind == Kind::close_bracket) break;
                if (item.kind != Kind::word && item.kind != Kind::number) {
                    pos = at;
                    return std::nullopt;
                }
                list += " " + item.text;
            }
            pos = at + 1;
            return list + " ]";
        }
        default:
            return std::nullopt;
    }
}

bool is_attribute_value(std::string_view text) {
    std::vector<Token> tokens;
    try {
        tokens = tokenize(text, "");
    } catch (const ConfigError&) {
        return false;
    }
    std::size_t pos = 0;
    const std::optional<std::string> value = read_attribute_value(tokens, pos);
    return value && *value == text && tokens[pos].kind == Token::Kind::end;
}

}  // namespace tessera::core::detail
