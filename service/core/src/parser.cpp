// Recursive descent over the token stream, one function per block of the
// grammar. Every block knows its keywords, so an unknown one is reported
// with the list of what would have been accepted there.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>

#include "attribute_syntax.hpp"
#include "lexer.hpp"
#include "number_text.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/sort_last_schedule.hpp"

namespace tessera::core {

namespace {

using detail::Token;
using Kind = Token::Kind;
using detail::Keywords;
using namespace detail::attribute_names;

// Keywords of blocks whose settings are partly model fields.
const Keywords observer_keys = {"name",       "eye_base",      "eye_left",
                                "eye_right",  "eye_cyclop",    "focus_distance",
                                "focus_mode", "opencv_camera", "vrpn_tracker"};
const Keywords load_equalizer_keys = {"mode", "damping", "boundary", "resistance",
                                      "assemble_only_limit"};
const Keywords dfr_equalizer_keys = {"framerate", "damping"};
const Keywords tile_equalizer_keys = {"name", "size"};
const Keywords no_keys = {};

bool contains(Keywords keys, std::string_view word) {
    return std::find(keys.begin(), keys.end(), word) != keys.end();
}

std::string join(Keywords keys) {
    std::string out;
    for (std::string_view key : keys) {
        if (!out.empty()) out += ", ";
        out += key;
    }
    return out;
}

class Parser {
public:
    Parser(std::string_view text, std::string_view file_name)
        : tokens_(detail::tokenize(text, file_name)), file_(file_name) {}

    ConfigFile file() {
        ConfigFile result;
        if (peek().kind == Kind::header) {
            next();
            const Token version = next();
            if (version.kind != Kind::number && version.kind != Kind::word)
                unexpected(version, "the #Equalizer header", "a version such as 1.1");
            result.version = version.text;
            const Token ascii = next();
            if (ascii.kind != Kind::word || ascii.text != "ascii")
                unexpected(ascii, "the #Equalizer header", "ascii");
        }
        if (at_word("global")) {
            next();
            result.global = attribute_block("global", global_attributes);
        }
        const Token server = next();
        if (server.kind != Kind::word || server.text != "server")
            unexpected(server, "the file", result.global.empty() ? "global, server" : "server");
        block("server", {"connection", "config"}, [&](const Token& key) {
            if (key.text == "connection") {
                result.server_connections.push_back(connection(key));
            } else {
                result.configs.push_back(config(key));
            }
        });
        const Token end = next();
        if (end.kind != Kind::end) unexpected(end, "the file", "end of file after server { }");
        return result;
    }

private:
    // ---- tokens ----------------------------------------------------------

    const Token& peek() const { return tokens_[pos_]; }
    Token next() {
        const Token& token = tokens_[pos_];
        if (token.kind != Kind::end) ++pos_;
        return token;
    }
    bool at(Kind kind) const { return peek().kind == kind; }
    bool at_word(std::string_view word) const {
        return peek().kind == Kind::word && peek().text == word;
    }
    SourceLocation where(const Token& token) const {
        return SourceLocation{file_, token.line, token.column};
    }

    [[noreturn]] void unexpected(const Token& token, std::string_view context,
                                 std::string_view expected) const {
        throw ConfigError(where(token), "unexpected " + detail::describe(token) + " in " +
                                            std::string(context) + "; expected " +
                                            std::string(expected));
    }
    [[noreturn]] void unknown(const Token& token, std::string_view context, Keywords keys) const {
        unexpected(token, context, "one of: " + join(keys) + ", }");
    }

    void expect(Kind kind, std::string_view context, std::string_view shown) {
        const Token token = next();
        if (token.kind != kind) unexpected(token, context, shown);
    }

    // `{ key … key … }`: calls on_key for each keyword of keys.
    template <typename OnKey>
    void block(std::string_view context, Keywords keys, OnKey&& on_key) {
        expect(Kind::open_brace, context, "\"{\"");
        for (;;) {
            const Token key = next();
            if (key.kind == Kind::close_brace) return;
            if (key.kind != Kind::word || !contains(keys, key.text)) unknown(key, context, keys);
            on_key(key);
        }
    }

    // ---- values ----------------------------------------------------------

    std::string string_value(std::string_view context) {
        const Token token = next();
        if (token.kind != Kind::string) unexpected(token, context, "a quoted string");
        return token.text;
    }

    double number(std::string_view context) {
        const Token token = next();
        if (token.kind != Kind::number) unexpected(token, context, "a number");
        return token.number;
    }

    int integer(std::string_view context) {
        const Token token = next();
        if (token.kind != Kind::number || token.number != std::floor(token.number) ||
            std::abs(token.number) > 2147483647.0)
            unexpected(token, context, "an integer");
        return static_cast<int>(token.number);
    }

    template <std::size_t N>
    std::array<double, N> numbers(std::string_view context) {
        expect(Kind::open_bracket, context, "\"[\"");
        std::array<double, N> values{};
        for (double& value : values) value = number(context);
        expect(Kind::close_bracket, context, "\"]\" after " + std::to_string(N) + " numbers");
        return values;
    }

    template <std::size_t N>
    std::array<int, N> integers(std::string_view context) {
        expect(Kind::open_bracket, context, "\"[\"");
        std::array<int, N> values{};
        for (int& value : values) value = integer(context);
        expect(Kind::close_bracket, context, "\"]\" after " + std::to_string(N) + " integers");
        return values;
    }

    Vec3 vec3(std::string_view context) {
        const auto v = numbers<3>(context);
        return Vec3{v[0], v[1], v[2]};
    }

    Viewport viewport(std::string_view context) {
        const auto v = numbers<4>(context);
        return Viewport{v[0], v[1], v[2], v[3]};
    }

    // `compositing NAME`, the names from the schedules' one table, and
    // radix_k's group size where one follows.
    void compositing(Compound& result) {
        const Token token = next();
        const auto named = token.kind == Kind::word ? compositing_named(token.text) : std::nullopt;
        if (!named) {
            std::string names;
            for (const Compositing c : compositings) {
                names += (names.empty() ? "" : ", ") + std::string(compositing_name(c));
            }
            unexpected(token, "compound compositing", "one of: " + names);
        }
        result.compositing = *named;
        if (*named != Compositing::radix_k || !at(Kind::number)) return;
        const Token k_token = peek();
        const int k = integer("compositing radix_k");
        if (k < 2) unexpected(k_token, "compositing radix_k", "a group size of 2 or more");
        result.radix = k;
    }

    // One word from choices, as its index.
    std::size_t choice(std::string_view context, Keywords choices) {
        const Token token = next();
        if (token.kind == Kind::word) {
            const auto found = std::find(choices.begin(), choices.end(), token.text);
            if (found != choices.end()) return static_cast<std::size_t>(found - choices.begin());
        }
        unexpected(token, context, "one of: " + join(choices));
    }

    // `[ A B … ]` of flag words; the bits follow the order of names.
    std::uint8_t flags(std::string_view context, Keywords names,
                       std::initializer_list<std::uint8_t> bits) {
        expect(Kind::open_bracket, context, "\"[\"");
        std::uint8_t mask = 0;
        for (;;) {
            const Token token = next();
            if (token.kind == Kind::close_bracket) return mask;
            const auto found = std::find(names.begin(), names.end(), token.text);
            if (token.kind != Kind::word || found == names.end())
                unexpected(token, context, "one of: " + join(names) + ", ]");
            mask |= *(bits.begin() + (found - names.begin()));
        }
    }

    EyeMask eyes(std::string_view context) {
        return EyeMask::from_bits(
            flags(context, {"CYCLOP", "LEFT", "RIGHT"},
                  {static_cast<std::uint8_t>(Eye::cyclop), static_cast<std::uint8_t>(Eye::left),
                   static_cast<std::uint8_t>(Eye::right)}));
    }
    TaskMask tasks(std::string_view context) {
        return TaskMask::from_bits(
            flags(context, {"CLEAR", "DRAW", "ASSEMBLE", "READBACK"},
                  {static_cast<std::uint8_t>(Task::clear), static_cast<std::uint8_t>(Task::draw),
                   static_cast<std::uint8_t>(Task::assemble),
                   static_cast<std::uint8_t>(Task::readback)}));
    }
    BufferMask buffers(std::string_view context) {
        return BufferMask::from_bits(flags(
            context, {"COLOR", "DEPTH"},
            {static_cast<std::uint8_t>(Buffer::color), static_cast<std::uint8_t>(Buffer::depth)}));
    }

    // `0` or `"name"`.
    Ref ref(std::string_view context) {
        const Token& token = peek();
        if (token.kind == Kind::string) return next().text;
        if (token.kind == Kind::number) return integer(context);
        unexpected(next(), context, "an index or a quoted name");
    }

    std::string attribute_value(std::string_view context) {
        std::optional<std::string> value = detail::read_attribute_value(tokens_, pos_);
        if (!value)
            unexpected(next(), context, "a string, a character, a number, a word or [ words ]");
        return *std::move(value);
    }

    Attribute attribute(const Token& key, std::string_view context) {
        return Attribute{key.text, attribute_value(std::string(context) + " " + key.text),
                         where(key)};
    }

    std::vector<Attribute> attribute_block(std::string_view context, Keywords names) {
        std::vector<Attribute> result;
        block(context, names, [&](const Token& key) { result.push_back(attribute(key, context)); });
        return result;
    }

    // ---- resources -------------------------------------------------------

    Connection connection(const Token& keyword) {
        Connection result;
        result.where = where(keyword);
        block("connection", connection_attributes,
              [&](const Token& key) { result.attributes.push_back(attribute(key, "connection")); });
        return result;
    }

    Config config(const Token& keyword) {
        Config result;
        result.where = where(keyword);
        block("config",
              {"name", "latency", "attributes", "appNode", "node", "observer", "layout", "canvas",
               "compound"},
              [&](const Token& key) {
                  if (key.text == "name") {
                      result.name = string_value("config name");
                  } else if (key.text == "latency") {
                      result.latency = integer("config latency");
                  } else if (key.text == "attributes") {
                      result.attributes = attribute_block("config attributes", config_attributes);
                  } else if (key.text == "appNode" || key.text == "node") {
                      result.nodes.push_back(node(key));
                  } else if (key.text == "observer") {
                      result.observers.push_back(observer(key));
                  } else if (key.text == "layout") {
                      result.layouts.push_back(layout(key));
                  } else if (key.text == "canvas") {
                      result.canvases.push_back(canvas(key));
                  } else {
                      result.compounds.push_back(compound(key));
                  }
              });
        return result;
    }

    Node node(const Token& keyword) {
        Node result;
        result.where = where(keyword);
        result.app_node = keyword.text == "appNode";
        const std::string context = keyword.text;
        block(context, {"name", "host", "connection", "attributes", "pipe"}, [&](const Token& key) {
            if (key.text == "name") {
                result.name = string_value(context + " name");
            } else if (key.text == "host") {
                result.host = string_value(context + " host");
            } else if (key.text == "connection") {
                result.connections.push_back(connection(key));
            } else if (key.text == "attributes") {
                result.attributes = attribute_block(context + " attributes", node_attributes);
            } else {
                result.pipes.push_back(pipe(key));
            }
        });
        return result;
    }

    Pipe pipe(const Token& keyword) {
        Pipe result;
        result.where = where(keyword);
        block("pipe", {"name", "device", "port", "attributes", "window"}, [&](const Token& key) {
            if (key.text == "name") {
                result.name = string_value("pipe name");
            } else if (key.text == "device") {
                result.device = integer("pipe device");
            } else if (key.text == "port") {
                result.port = integer("pipe port");
            } else if (key.text == "attributes") {
                result.attributes = attribute_block("pipe attributes", pipe_attributes);
            } else {
                result.windows.push_back(window(key));
            }
        });
        return result;
    }

    // Equalizer's rule for windows and channels: a viewport with any value
    // above 1 is in pixels, otherwise it is a fraction of the parent.
    WindowViewport pixels_or_fraction(const Token& key, const std::string& owner) {
        const Viewport v = viewport(owner + " viewport");
        if (v.x <= 1 && v.y <= 1 && v.w <= 1 && v.h <= 1) return v;
        for (double value : {v.x, v.y, v.w, v.h}) {
            if (value != std::floor(value) || std::abs(value) > 2147483647.0)
                throw ConfigError(where(key), owner + " viewport in pixels needs integers, got " +
                                                  detail::number_text(value));
        }
        return PixelViewport{static_cast<int>(v.x), static_cast<int>(v.y), static_cast<int>(v.w),
                             static_cast<int>(v.h)};
    }

    Window window(const Token& keyword) {
        Window result;
        result.where = where(keyword);
        block("window", {"name", "viewport", "attributes", "channel"}, [&](const Token& key) {
            if (key.text == "name") {
                result.name = string_value("window name");
            } else if (key.text == "viewport") {
                result.viewport = pixels_or_fraction(key, "window");
            } else if (key.text == "attributes") {
                result.attributes = attribute_block("window attributes", window_attributes);
            } else {
                result.channels.push_back(channel(key));
            }
        });
        return result;
    }

    Channel channel(const Token& keyword) {
        Channel result;
        result.where = where(keyword);
        block("channel", {"name", "viewport", "attributes"}, [&](const Token& key) {
            if (key.text == "name") {
                result.name = string_value("channel name");
            } else if (key.text == "viewport") {
                const WindowViewport v = pixels_or_fraction(key, "channel");
                if (const auto* pixels = std::get_if<PixelViewport>(&v)) {
                    result.pixel_viewport = *pixels;
                } else {
                    result.viewport = std::get<Viewport>(v);
                }
            } else {
                result.attributes = attribute_block("channel attributes", channel_attributes);
            }
        });
        return result;
    }

    // ---- display description ---------------------------------------------

    Observer observer(const Token& keyword) {
        Observer result;
        result.where = where(keyword);
        block("observer", observer_keys, [&](const Token& key) {
            if (key.text == "name") {
                result.name = string_value("observer name");
            } else {
                result.attributes.push_back(attribute(key, "observer"));
            }
        });
        return result;
    }

    Layout layout(const Token& keyword) {
        Layout result;
        result.where = where(keyword);
        block("layout", {"name", "view"}, [&](const Token& key) {
            if (key.text == "name") {
                result.name = string_value("layout name");
            } else {
                result.views.push_back(view(key));
            }
        });
        return result;
    }

    Wall wall(std::string_view owner) {
        const std::string context = std::string(owner) + " wall";
        Wall result;
        block(context, {"bottom_left", "bottom_right", "top_left", "type"}, [&](const Token& key) {
            if (key.text == "bottom_left") {
                result.bottom_left = vec3(context + " bottom_left");
            } else if (key.text == "bottom_right") {
                result.bottom_right = vec3(context + " bottom_right");
            } else if (key.text == "top_left") {
                result.top_left = vec3(context + " top_left");
            } else {
                result.type = choice(context + " type", {"fixed", "HMD"}) == 0 ? Wall::Type::fixed
                                                                               : Wall::Type::hmd;
            }
        });
        return result;
    }

    Projection projection(std::string_view owner) {
        const std::string context = std::string(owner) + " projection";
        Projection result;
        block(context, {"origin", "distance", "fov", "hpr"}, [&](const Token& key) {
            if (key.text == "origin") {
                result.origin = vec3(context + " origin");
            } else if (key.text == "distance") {
                result.distance = number(context + " distance");
            } else if (key.text == "fov") {
                result.fov = numbers<2>(context + " fov");
            } else {
                result.hpr = vec3(context + " hpr");
            }
        });
        return result;
    }

    View view(const Token& keyword) {
        View result;
        result.where = where(keyword);
        block("view", {"name", "observer", "mode", "viewport", "wall", "projection", "attributes"},
              [&](const Token& key) {
                  if (key.text == "name") {
                      result.name = string_value("view name");
                  } else if (key.text == "observer") {
                      result.observer = ref("view observer");
                  } else if (key.text == "mode") {
                      result.mode = choice("view mode", {"MONO", "STEREO"}) == 0
                                        ? View::Mode::mono
                                        : View::Mode::stereo;
                  } else if (key.text == "viewport") {
                      result.viewport = viewport("view viewport");
                  } else if (key.text == "wall") {
                      result.frustum = wall("view");
                  } else if (key.text == "projection") {
                      result.frustum = projection("view");
                  } else {
                      result.attributes = attribute_block("view attributes", view_attributes);
                  }
              });
        return result;
    }

    SwapBarrier swap_barrier(const Token& keyword) {
        SwapBarrier result;
        result.where = where(keyword);
        block("swapbarrier", {"name", "NV_group", "NV_barrier"}, [&](const Token& key) {
            if (key.text == "name") {
                result.name = string_value("swapbarrier name");
            } else if (key.text == "NV_group") {
                result.nv_group = true;
                result.nv_group_id = integer("swapbarrier NV_group");
            } else {
                result.nv_barrier = true;
                result.nv_barrier_id = integer("swapbarrier NV_barrier");
            }
        });
        return result;
    }

    Canvas canvas(const Token& keyword) {
        Canvas result;
        result.where = where(keyword);
        block("canvas", {"name", "layout", "wall", "projection", "swapbarrier", "segment"},
              [&](const Token& key) {
                  if (key.text == "name") {
                      result.name = string_value("canvas name");
                  } else if (key.text == "layout") {
                      if (at_word("OFF")) {
                          next();
                          result.layouts.emplace_back(layout_off);
                      } else {
                          result.layouts.push_back(ref("canvas layout"));
                      }
                  } else if (key.text == "wall") {
                      result.frustum = wall("canvas");
                  } else if (key.text == "projection") {
                      result.frustum = projection("canvas");
                  } else if (key.text == "swapbarrier") {
                      result.swap_barrier = swap_barrier(key);
                  } else {
                      result.segments.push_back(segment(key));
                  }
              });
        return result;
    }

    Segment segment(const Token& keyword) {
        Segment result;
        result.where = where(keyword);
        block("segment",
              {"name", "channel", "viewport", "eye", "wall", "projection", "swapbarrier"},
              [&](const Token& key) {
                  if (key.text == "name") {
                      result.name = string_value("segment name");
                  } else if (key.text == "channel") {
                      result.channel_where = where(peek());
                      result.channel = ref("segment channel");
                  } else if (key.text == "viewport") {
                      result.viewport = viewport("segment viewport");
                  } else if (key.text == "eye") {
                      result.eyes = eyes("segment eye");
                  } else if (key.text == "wall") {
                      result.frustum = wall("segment");
                  } else if (key.text == "projection") {
                      result.frustum = projection("segment");
                  } else {
                      result.swap_barrier = swap_barrier(key);
                  }
              });
        return result;
    }

    // ---- compounds -------------------------------------------------------

    // `( canvas R segment R layout R view R )`, parts in any order.
    ViewSegmentRef view_segment_ref() {
        ViewSegmentRef result;
        static const Keywords parts = {"canvas", "segment", "layout", "view"};
        expect(Kind::open_paren, "compound channel", "a quoted name or \"(\"");
        for (;;) {
            const Token key = next();
            if (key.kind == Kind::close_paren) return result;
            if (key.kind != Kind::word || !contains(parts, key.text))
                unexpected(key, "compound channel ( )", "one of: " + join(parts) + ", )");
            std::optional<Ref>& part = key.text == "canvas"    ? result.canvas
                                       : key.text == "segment" ? result.segment
                                       : key.text == "layout"  ? result.layout
                                                               : result.view;
            if (part) throw ConfigError(where(key), "channel ( ) names " + key.text + " twice");
            part = ref("compound channel " + key.text);
        }
    }

    Frame frame(const Token& keyword) {
        Frame result;
        result.where = where(keyword);
        const std::string context = keyword.text;
        block(context, {"name", "buffer", "viewport", "type", "zoom"}, [&](const Token& key) {
            if (key.text == "name") {
                result.name = string_value(context + " name");
            } else if (key.text == "buffer") {
                result.buffers = buffers(context + " buffer");
            } else if (key.text == "viewport") {
                result.viewport = viewport(context + " viewport");
            } else if (key.text == "type") {
                result.type = choice(context + " type", {"memory", "texture"}) == 0
                                  ? Frame::Type::memory
                                  : Frame::Type::texture;
            } else {
                result.zoom = numbers<2>(context + " zoom");
            }
        });
        return result;
    }

    Equalizer equalizer(const Token& keyword) {
        static const Keywords kinds = {"load_equalizer",      "tree_equalizer", "view_equalizer",
                                       "framerate_equalizer", "DFR_equalizer",  "monitor_equalizer",
                                       "tile_equalizer"};
        Equalizer result;
        result.where = where(keyword);
        result.kind = static_cast<Equalizer::Kind>(
            std::find(kinds.begin(), kinds.end(), keyword.text) - kinds.begin());
        const std::string context = keyword.text;
        const Keywords& keys =
            result.kind == Equalizer::Kind::load || result.kind == Equalizer::Kind::tree
                ? load_equalizer_keys
            : result.kind == Equalizer::Kind::dfr  ? dfr_equalizer_keys
            : result.kind == Equalizer::Kind::tile ? tile_equalizer_keys
                                                   : no_keys;
        block(context, keys, [&](const Token& key) {
            if (key.text == "mode") {
                result.mode = static_cast<Equalizer::Mode>(
                    choice(context + " mode", {"2D", "DB", "HORIZONTAL", "VERTICAL"}));
            } else if (key.text == "damping") {
                result.damping = number(context + " damping");
            } else if (key.text == "framerate") {
                result.framerate = number(context + " framerate");
            } else if (key.text == "size" && at(Kind::open_bracket)) {
                result.tile_size = integers<2>(context + " size");
            } else {
                result.attributes.push_back(attribute(key, context));
            }
        });
        return result;
    }

    PixelKernel pixel_kernel(const Token& keyword, std::size_t count) {
        PixelKernel result;
        result.where = where(keyword);
        const std::string context = "compound " + keyword.text;
        expect(Kind::open_bracket, context, "\"[\"");
        for (std::size_t i = 0; i < count; ++i) result.values[i] = integer(context);
        expect(Kind::close_bracket, context, "\"]\" after " + std::to_string(count) + " integers");
        return result;
    }

    // Real configs nest compounds a handful deep; the bound keeps the
    // recursion here and in everything that walks the tree finite on
    // hostile input, and matches what the JSON form can nest.
    static constexpr int max_compound_depth = 64;

    Compound compound(const Token& keyword) {
        if (compound_depth_ == max_compound_depth)
            throw ConfigError(where(keyword),
                              "compounds nested deeper than " + std::to_string(max_compound_depth));
        ++compound_depth_;
        Compound result = compound_body(keyword);
        --compound_depth_;
        return result;
    }

    Compound compound_body(const Token& keyword) {
        Compound result;
        result.where = where(keyword);
        block("compound",
              {"name",
               "channel",
               "task",
               "buffer",
               "buffers",
               "viewport",
               "range",
               "eye",
               "wall",
               "projection",
               "swapbarrier",
               "inputframe",
               "outputframe",
               "load_equalizer",
               "tree_equalizer",
               "view_equalizer",
               "framerate_equalizer",
               "DFR_equalizer",
               "monitor_equalizer",
               "tile_equalizer",
               "attributes",
               "period",
               "phase",
               "pixel",
               "subpixel",
               "zoom",
               "compositing",
               "compound"},
              [&](const Token& key) {
                  const std::string& k = key.text;
                  if (k == "name") {
                      result.name = string_value("compound name");
                  } else if (k == "channel") {
                      result.channel_where = where(peek());
                      if (at(Kind::string)) {
                          result.channel = next().text;
                      } else {
                          result.channel = view_segment_ref();
                      }
                  } else if (k == "task") {
                      result.tasks = tasks("compound task");
                  } else if (k == "buffer" || k == "buffers") {
                      result.buffers = buffers("compound " + k);
                  } else if (k == "viewport") {
                      result.viewport = viewport("compound viewport");
                  } else if (k == "range") {
                      const auto r = numbers<2>("compound range");
                      result.range = Range{r[0], r[1]};
                  } else if (k == "eye") {
                      result.eyes = eyes("compound eye");
                  } else if (k == "wall") {
                      result.frustum = wall("compound");
                  } else if (k == "projection") {
                      result.frustum = projection("compound");
                  } else if (k == "swapbarrier") {
                      result.swap_barrier = swap_barrier(key);
                  } else if (k == "inputframe") {
                      result.input_frames.push_back(frame(key));
                  } else if (k == "outputframe") {
                      result.output_frames.push_back(frame(key));
                  } else if (k.ends_with("_equalizer")) {
                      result.equalizers.push_back(equalizer(key));
                  } else if (k == "attributes") {
                      result.attributes =
                          attribute_block("compound attributes", compound_attributes);
                  } else if (k == "period") {
                      result.period = integer("compound period");
                  } else if (k == "phase") {
                      result.phase = integer("compound phase");
                  } else if (k == "pixel") {
                      result.pixel = pixel_kernel(key, 4);
                  } else if (k == "subpixel") {
                      result.subpixel = pixel_kernel(key, 2);
                  } else if (k == "zoom") {
                      result.zoom = numbers<2>("compound zoom");
                  } else if (k == "compositing") {
                      compositing(result);
                  } else {
                      result.children.push_back(compound(key));
                  }
              });
        return result;
    }

    std::vector<Token> tokens_;
    std::string file_;
    std::size_t pos_ = 0;
    int compound_depth_ = 0;
};

}  // namespace

ConfigFile parse_config(std::string_view text, std::string_view file_name) {
    return Parser(text, file_name).file();
}

}  // namespace tessera::core
