// The config message read back into the model, every field checked against
// what the text form can carry, with its field path in the error.
#include <algorithm>
#include <string>

#include "attribute_syntax.hpp"
#include "config_message_names.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/config_json.hpp"

namespace tessera::core {

namespace {

using detail::message_name;

using namespace detail::attribute_names;
const detail::Keywords no_attributes = {};

// A field path in the JSON: configs[0].compounds[1].tasks.
class Path {
public:
    Path() = default;
    explicit Path(std::string text) : text_(std::move(text)) {}
    Path operator/(std::string_view field) const {
        return Path(text_.empty() ? std::string(field) : text_ + "." + std::string(field));
    }
    Path operator()(std::string_view field, int index) const {
        return *this / (std::string(field) + "[" + std::to_string(index) + "]");
    }
    SourceLocation where() const { return SourceLocation{text_, 0, 0}; }
    [[noreturn]] void fail(const std::string& message) const {
        throw ConfigError(where(), message);
    }

private:
    std::string text_;
};

Vec3 get(const v1::Vec3& v) { return Vec3{v.x(), v.y(), v.z()}; }
Viewport get(const v1::Viewport& v) { return Viewport{v.x(), v.y(), v.w(), v.h()}; }
PixelViewport get(const v1::PixelViewport& v) { return PixelViewport{v.x(), v.y(), v.w(), v.h()}; }
std::array<double, 2> get(const v1::Vec2& v) { return {v.x(), v.y()}; }

std::string join(detail::Keywords names) {
    std::string out;
    for (std::string_view name : names) {
        if (!out.empty()) out += ", ";
        out += name;
    }
    return out;
}

// Settings must be what the text form can carry: a name its block knows
// and one value in canonical form, or printing would write another config.
template <typename Repeated>
std::vector<Attribute> get_attributes(const Repeated& attributes, const Path& path,
                                      std::string_view block, detail::Keywords names,
                                      std::string_view field = "attributes") {
    std::vector<Attribute> out;
    for (int i = 0; i < attributes.size(); ++i) {
        const Path at = path(field, i);
        const std::string& name = attributes[i].name();
        const std::string& value = attributes[i].value();
        if (std::find(names.begin(), names.end(), name) == names.end())
            (at / "name")
                .fail("unknown " + std::string(block) + " setting \"" + name + "\"; expected " +
                      (names.size() == 0 ? std::string("none") : "one of: " + join(names)));
        if (!detail::is_attribute_value(value))
            (at / "value")
                .fail("\"" + value +
                      "\" is not one value (a string, a character, a number, a word or "
                      "[ words ]) in its canonical form");
        out.push_back(Attribute{name, value, at.where()});
    }
    return out;
}

// The text form cannot carry a line break inside a quoted name.
const std::string& text(const std::string& value, const Path& path) {
    if (value.find('\n') != std::string::npos) path.fail("a name cannot hold a line break");
    return value;
}

Ref get(const v1::Ref& ref, const Path& path) {
    switch (ref.ref_case()) {
        case v1::Ref::kIndex:
            return ref.index();
        case v1::Ref::kName:
            return text(ref.name(), path / "name");
        default:
            path.fail("reference holds neither index nor name");
    }
}

template <typename Mask, typename Set, typename Convert>
Mask get_mask(const Set& set, const Path& path, Convert convert) {
    Mask mask;
    for (int i = 0; i < set.values_size(); ++i)
        mask = mask | convert(set.values(i), path("values", i));
    return mask;
}

EyeMask get(const v1::EyeSet& set, const Path& path) {
    return get_mask<EyeMask>(set, path, [](int value, const Path& at) -> EyeMask {
        switch (value) {
            case v1::EYE_CYCLOP:
                return Eye::cyclop;
            case v1::EYE_LEFT:
                return Eye::left;
            case v1::EYE_RIGHT:
                return Eye::right;
            default:
                at.fail("eye unspecified; expected one of: EYE_CYCLOP, EYE_LEFT, EYE_RIGHT");
        }
    });
}

TaskMask get(const v1::TaskSet& set, const Path& path) {
    return get_mask<TaskMask>(set, path, [](int value, const Path& at) -> TaskMask {
        switch (value) {
            case v1::TASK_CLEAR:
                return Task::clear;
            case v1::TASK_DRAW:
                return Task::draw;
            case v1::TASK_ASSEMBLE:
                return Task::assemble;
            case v1::TASK_READBACK:
                return Task::readback;
            default:
                at.fail(
                    "task unspecified; expected one of: TASK_CLEAR, TASK_DRAW, TASK_ASSEMBLE, "
                    "TASK_READBACK");
        }
    });
}

BufferMask get(const v1::BufferSet& set, const Path& path) {
    return get_mask<BufferMask>(set, path, [](int value, const Path& at) -> BufferMask {
        switch (value) {
            case v1::BUFFER_COLOR:
                return Buffer::color;
            case v1::BUFFER_DEPTH:
                return Buffer::depth;
            default:
                at.fail("buffer unspecified; expected one of: BUFFER_COLOR, BUFFER_DEPTH");
        }
    });
}

Wall get(const v1::Wall& m, const Path& path) {
    if (!m.has_bottom_left()) (path / "bottom_left").fail("missing wall corner");
    if (!m.has_bottom_right()) (path / "bottom_right").fail("missing wall corner");
    if (!m.has_top_left()) (path / "top_left").fail("missing wall corner");
    Wall wall{get(m.bottom_left()), get(m.bottom_right()), get(m.top_left()), Wall::Type::fixed};
    switch (m.type()) {
        case v1::WALL_TYPE_FIXED:
            break;
        case v1::WALL_TYPE_HMD:
            wall.type = Wall::Type::hmd;
            break;
        default:
            (path / "type")
                .fail("wall type unspecified; expected one of: WALL_TYPE_FIXED, WALL_TYPE_HMD");
    }
    return wall;
}

Projection get(const v1::Projection& m, const Path& path) {
    if (!m.has_origin()) (path / "origin").fail("missing projection origin");
    if (!m.has_fov()) (path / "fov").fail("missing projection fov");
    if (!m.has_hpr()) (path / "hpr").fail("missing projection hpr");
    return Projection{get(m.origin()), m.distance(), get(m.fov()), get(m.hpr())};
}

template <typename Message>
std::optional<Frustum> get_frustum(const Message& m, const Path& path) {
    if (m.has_wall()) return get(m.wall(), path / "wall");
    if (m.has_projection()) return get(m.projection(), path / "projection");
    return std::nullopt;
}

Compositing get(v1::Compositing m, const Path& path) {
    std::string expected;
    for (const Compositing c : compositings) {
        if (v1::Compositing_Name(m) == message_name(c)) return c;
        expected += (expected.empty() ? "" : ", ") + message_name(c);
    }
    path.fail("compositing unspecified; expected one of: " + expected);
}

SwapBarrier get(const v1::SwapBarrier& m, const Path& path) {
    SwapBarrier b;
    b.name = text(m.name(), path / "name");
    b.nv_group = m.has_nv_group();
    b.nv_group_id = m.nv_group();
    b.nv_barrier = m.has_nv_barrier();
    b.nv_barrier_id = m.nv_barrier();
    b.where = path.where();
    return b;
}

Connection get(const v1::Connection& m, const Path& path) {
    return Connection{get_attributes(m.attributes(), path, "connection", connection_attributes),
                      path.where()};
}

// Windows and channels: the text form tells pixels from fractions by value
// (any value above 1 means pixels), so each must keep to its side.
Viewport fraction_area(const v1::Viewport& m, const Path& path) {
    const Viewport v = get(m);
    if (v.x > 1 || v.y > 1 || v.w > 1 || v.h > 1)
        path.fail("a value above 1 reads as pixels in the text form; use pixel_viewport");
    return v;
}

PixelViewport pixel_area(const v1::PixelViewport& m, const Path& path) {
    const PixelViewport v = get(m);
    if (v.x <= 1 && v.y <= 1 && v.w <= 1 && v.h <= 1)
        path.fail("values of at most 1 read as fractions in the text form; use viewport");
    return v;
}

Channel get(const v1::Channel& m, const Path& path) {
    Channel c;
    c.name = text(m.name(), path / "name");
    if (m.has_viewport()) c.viewport = fraction_area(m.viewport(), path / "viewport");
    if (m.has_pixel_viewport())
        c.pixel_viewport = pixel_area(m.pixel_viewport(), path / "pixel_viewport");
    c.attributes = get_attributes(m.attributes(), path, "channel", channel_attributes);
    c.where = path.where();
    return c;
}

Window get(const v1::Window& m, const Path& path) {
    Window w;
    w.name = text(m.name(), path / "name");
    if (m.has_viewport()) {
        w.viewport = fraction_area(m.viewport(), path / "viewport");
    } else if (m.has_pixel_viewport()) {
        w.viewport = pixel_area(m.pixel_viewport(), path / "pixel_viewport");
    }
    w.attributes = get_attributes(m.attributes(), path, "window", window_attributes);
    for (int i = 0; i < m.channels_size(); ++i)
        w.channels.push_back(get(m.channels(i), path("channels", i)));
    w.where = path.where();
    return w;
}

Pipe get(const v1::Pipe& m, const Path& path) {
    Pipe p;
    p.name = text(m.name(), path / "name");
    if (m.has_device()) p.device = m.device();
    if (m.has_port()) p.port = m.port();
    p.attributes = get_attributes(m.attributes(), path, "pipe", pipe_attributes);
    for (int i = 0; i < m.windows_size(); ++i)
        p.windows.push_back(get(m.windows(i), path("windows", i)));
    p.where = path.where();
    return p;
}

Node get(const v1::Node& m, const Path& path) {
    Node n;
    n.name = text(m.name(), path / "name");
    if (m.has_host()) n.host = text(m.host(), path / "host");
    n.app_node = m.app_node();
    for (int i = 0; i < m.connections_size(); ++i)
        n.connections.push_back(get(m.connections(i), path("connections", i)));
    n.attributes = get_attributes(m.attributes(), path, "node", node_attributes);
    for (int i = 0; i < m.pipes_size(); ++i) n.pipes.push_back(get(m.pipes(i), path("pipes", i)));
    n.where = path.where();
    return n;
}

Observer get(const v1::Observer& m, const Path& path) {
    return Observer{text(m.name(), path / "name"),
                    get_attributes(m.attributes(), path, "observer", observer_attributes),
                    path.where()};
}

View get(const v1::View& m, const Path& path) {
    View v;
    v.name = text(m.name(), path / "name");
    if (m.has_observer()) v.observer = get(m.observer(), path / "observer");
    if (m.has_mode()) {
        switch (m.mode()) {
            case v1::VIEW_MODE_MONO:
                v.mode = View::Mode::mono;
                break;
            case v1::VIEW_MODE_STEREO:
                v.mode = View::Mode::stereo;
                break;
            default:
                (path / "mode")
                    .fail(
                        "view mode unspecified; expected one of: VIEW_MODE_MONO, VIEW_MODE_STEREO");
        }
    }
    if (m.has_viewport()) v.viewport = get(m.viewport());
    v.frustum = get_frustum(m, path);
    v.attributes = get_attributes(m.attributes(), path, "view", view_attributes);
    v.where = path.where();
    return v;
}

Layout get(const v1::Layout& m, const Path& path) {
    Layout l;
    l.name = text(m.name(), path / "name");
    for (int i = 0; i < m.views_size(); ++i) l.views.push_back(get(m.views(i), path("views", i)));
    l.where = path.where();
    return l;
}

Segment get(const v1::Segment& m, const Path& path) {
    Segment s;
    s.name = text(m.name(), path / "name");
    if (m.has_channel()) {
        s.channel = get(m.channel(), path / "channel");
        s.channel_where = (path / "channel").where();
    }
    if (m.has_viewport()) s.viewport = get(m.viewport());
    if (m.has_eyes()) s.eyes = get(m.eyes(), path / "eyes");
    s.frustum = get_frustum(m, path);
    if (m.has_swap_barrier()) s.swap_barrier = get(m.swap_barrier(), path / "swap_barrier");
    s.where = path.where();
    return s;
}

Canvas get(const v1::Canvas& m, const Path& path) {
    Canvas c;
    c.name = text(m.name(), path / "name");
    for (int i = 0; i < m.layouts_size(); ++i) {
        const v1::CanvasLayout& l = m.layouts(i);
        switch (l.layout_case()) {
            case v1::CanvasLayout::kIndex:
                c.layouts.emplace_back(l.index());
                break;
            case v1::CanvasLayout::kName:
                c.layouts.emplace_back(text(l.name(), path("layouts", i) / "name"));
                break;
            case v1::CanvasLayout::kOff:
                if (!l.off()) path("layouts", i).fail("\"off\" must be true when given");
                c.layouts.emplace_back(layout_off);
                break;
            default:
                path("layouts", i).fail("layout holds neither index, name nor off");
        }
    }
    c.frustum = get_frustum(m, path);
    if (m.has_swap_barrier()) c.swap_barrier = get(m.swap_barrier(), path / "swap_barrier");
    for (int i = 0; i < m.segments_size(); ++i)
        c.segments.push_back(get(m.segments(i), path("segments", i)));
    c.where = path.where();
    return c;
}

Frame get(const v1::Frame& m, const Path& path) {
    Frame f;
    f.name = text(m.name(), path / "name");
    if (m.has_buffers()) f.buffers = get(m.buffers(), path / "buffers");
    if (m.has_viewport()) f.viewport = get(m.viewport());
    if (m.has_type()) {
        switch (m.type()) {
            case v1::FRAME_TYPE_MEMORY:
                f.type = Frame::Type::memory;
                break;
            case v1::FRAME_TYPE_TEXTURE:
                f.type = Frame::Type::texture;
                break;
            default:
                (path / "type")
                    .fail(
                        "frame type unspecified; expected one of: FRAME_TYPE_MEMORY, "
                        "FRAME_TYPE_TEXTURE");
        }
    }
    if (m.has_zoom()) f.zoom = get(m.zoom());
    f.where = path.where();
    return f;
}

Equalizer get(const v1::Equalizer& m, const Path& path) {
    Equalizer e;
    if (m.kind() < v1::EQUALIZER_KIND_LOAD || m.kind() > v1::EQUALIZER_KIND_TILE)
        (path / "kind").fail("equalizer kind unspecified");
    e.kind = static_cast<Equalizer::Kind>(m.kind() - 1);
    if (m.has_mode()) {
        if (m.mode() < v1::EQUALIZER_MODE_2D || m.mode() > v1::EQUALIZER_MODE_VERTICAL)
            (path / "mode").fail("equalizer mode unspecified");
        e.mode = static_cast<Equalizer::Mode>(m.mode() - 1);
    }
    if (m.has_damping()) e.damping = m.damping();
    if (m.has_framerate()) e.framerate = m.framerate();
    if (m.has_tile_size())
        e.tile_size = std::array<int, 2>{m.tile_size().width(), m.tile_size().height()};
    const bool load = e.kind == Equalizer::Kind::load || e.kind == Equalizer::Kind::tree;
    const bool tile = e.kind == Equalizer::Kind::tile;
    e.attributes = get_attributes(m.attributes(), path, "equalizer",
                                  load   ? load_equalizer_attributes
                                  : tile ? tile_equalizer_attributes
                                         : no_attributes);
    for (std::size_t i = 0; i < e.attributes.size(); ++i) {
        // The text form reads `size [ w h ]` as the tile size itself.
        if (e.attributes[i].name == "size" && e.attributes[i].value.starts_with("["))
            (path("attributes", static_cast<int>(i)) / "value")
                .fail("a tile size [ w h ] belongs in tile_size");
    }
    e.where = path.where();
    return e;
}

Compound get(const v1::Compound& m, const Path& path) {
    Compound c;
    c.name = text(m.name(), path / "name");
    switch (m.channel_case()) {
        case v1::Compound::kChannelName:
            c.channel = text(m.channel_name(), path / "channel_name");
            c.channel_where = (path / "channel_name").where();
            break;
        case v1::Compound::kViewSegment: {
            const v1::ViewSegmentRef& v = m.view_segment();
            const Path at = path / "view_segment";
            ViewSegmentRef ref;
            if (v.has_canvas()) ref.canvas = get(v.canvas(), at / "canvas");
            if (v.has_segment()) ref.segment = get(v.segment(), at / "segment");
            if (v.has_layout()) ref.layout = get(v.layout(), at / "layout");
            if (v.has_view()) ref.view = get(v.view(), at / "view");
            c.channel = ref;
            c.channel_where = at.where();
            break;
        }
        default:
            break;
    }
    if (m.has_tasks()) c.tasks = get(m.tasks(), path / "tasks");
    if (m.has_buffers()) c.buffers = get(m.buffers(), path / "buffers");
    if (m.has_viewport()) c.viewport = get(m.viewport());
    if (m.has_range()) c.range = Range{m.range().start(), m.range().end()};
    if (m.has_eyes()) c.eyes = get(m.eyes(), path / "eyes");
    c.frustum = get_frustum(m, path);
    if (m.has_swap_barrier()) c.swap_barrier = get(m.swap_barrier(), path / "swap_barrier");
    if (m.has_compositing()) c.compositing = get(m.compositing(), path / "compositing");
    if (m.has_radix()) {
        if (!c.compositing || *c.compositing != Compositing::radix_k || m.radix() < 2) {
            (path / "radix")
                .fail("radix " + std::to_string(m.radix()) +
                      "; expected a group size of 2 or more beside compositing "
                      "COMPOSITING_RADIX_K");
        }
        c.radix = m.radix();
    }
    for (int i = 0; i < m.input_frames_size(); ++i)
        c.input_frames.push_back(get(m.input_frames(i), path("input_frames", i)));
    for (int i = 0; i < m.output_frames_size(); ++i)
        c.output_frames.push_back(get(m.output_frames(i), path("output_frames", i)));
    for (int i = 0; i < m.equalizers_size(); ++i)
        c.equalizers.push_back(get(m.equalizers(i), path("equalizers", i)));
    c.attributes = get_attributes(m.attributes(), path, "compound", compound_attributes);
    if (m.has_period()) c.period = m.period();
    if (m.has_phase()) c.phase = m.phase();
    if (m.has_pixel()) {
        const v1::Pixel& p = m.pixel();
        c.pixel = PixelKernel{{p.x(), p.y(), p.w(), p.h()}, (path / "pixel").where()};
    }
    if (m.has_subpixel())
        c.subpixel = PixelKernel{{m.subpixel().index(), m.subpixel().size(), 0, 0},
                                 (path / "subpixel").where()};
    if (m.has_zoom()) c.zoom = get(m.zoom());
    for (int i = 0; i < m.children_size(); ++i)
        c.children.push_back(get(m.children(i), path("children", i)));
    c.where = path.where();
    return c;
}

Config get(const v1::Config& m, const Path& path) {
    Config c;
    c.name = text(m.name(), path / "name");
    if (m.has_latency()) c.latency = m.latency();
    c.attributes = get_attributes(m.attributes(), path, "config", config_attributes);
    for (int i = 0; i < m.nodes_size(); ++i) c.nodes.push_back(get(m.nodes(i), path("nodes", i)));
    for (int i = 0; i < m.observers_size(); ++i)
        c.observers.push_back(get(m.observers(i), path("observers", i)));
    for (int i = 0; i < m.layouts_size(); ++i)
        c.layouts.push_back(get(m.layouts(i), path("layouts", i)));
    for (int i = 0; i < m.canvases_size(); ++i)
        c.canvases.push_back(get(m.canvases(i), path("canvases", i)));
    for (int i = 0; i < m.compounds_size(); ++i)
        c.compounds.push_back(get(m.compounds(i), path("compounds", i)));
    c.where = path.where();
    return c;
}

}  // namespace

ConfigFile from_proto(const v1::ConfigFile& message) {
    const Path root;
    ConfigFile file;
    file.version = message.version();
    if (!file.version.empty() &&
        (!detail::is_attribute_value(file.version) ||
         std::string_view("\"'[").find(file.version[0]) != std::string_view::npos))
        (root / "version").fail("version \"" + file.version + "\" is not a word or a number");
    file.global = get_attributes(message.global(), root, "global", global_attributes, "global");
    for (int i = 0; i < message.server_connections_size(); ++i)
        file.server_connections.push_back(
            get(message.server_connections(i), root("server_connections", i)));
    for (int i = 0; i < message.configs_size(); ++i)
        file.configs.push_back(get(message.configs(i), root("configs", i)));
    return file;
}

}  // namespace tessera::core
