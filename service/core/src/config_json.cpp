#include "tessera/core/config_json.hpp"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cctype>
#include <stdexcept>
#include <string>

#include "attribute_syntax.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/json_limits.hpp"
#include "tessera/core/sort_last_schedule.hpp"

namespace tessera::core {

namespace {

using namespace detail::attribute_names;
const detail::Keywords no_attributes = {};

// ---- model -> message -----------------------------------------------------

// Protobuf's JSON reads "-0" back as 0; the sign of a zero means nothing in
// a config, so it is dropped here and the JSON stays a fixed point.
double unsigned_zero(double value) { return value == 0 ? 0.0 : value; }

void put(const Vec3& v, v1::Vec3* out) {
    out->set_x(unsigned_zero(v.x));
    out->set_y(unsigned_zero(v.y));
    out->set_z(unsigned_zero(v.z));
}

void put(const Viewport& v, v1::Viewport* out) {
    out->set_x(unsigned_zero(v.x));
    out->set_y(unsigned_zero(v.y));
    out->set_w(unsigned_zero(v.w));
    out->set_h(unsigned_zero(v.h));
}

void put(const PixelViewport& v, v1::PixelViewport* out) {
    out->set_x(v.x);
    out->set_y(v.y);
    out->set_w(v.w);
    out->set_h(v.h);
}

void put(const std::array<double, 2>& v, v1::Vec2* out) {
    out->set_x(unsigned_zero(v[0]));
    out->set_y(unsigned_zero(v[1]));
}

template <typename Repeated>
void put(const std::vector<Attribute>& attributes, Repeated* out) {
    for (const Attribute& a : attributes) {
        v1::Attribute* m = out->Add();
        m->set_name(a.name);
        m->set_value(a.value);
    }
}

void put(const Ref& ref, v1::Ref* out) {
    if (const int* index = std::get_if<int>(&ref)) {
        out->set_index(*index);
    } else {
        out->set_name(std::get<std::string>(ref));
    }
}

void put(EyeMask mask, v1::EyeSet* out) {
    out->Clear();
    if (mask.has(Eye::cyclop)) out->add_values(v1::EYE_CYCLOP);
    if (mask.has(Eye::left)) out->add_values(v1::EYE_LEFT);
    if (mask.has(Eye::right)) out->add_values(v1::EYE_RIGHT);
}

void put(TaskMask mask, v1::TaskSet* out) {
    out->Clear();
    if (mask.has(Task::clear)) out->add_values(v1::TASK_CLEAR);
    if (mask.has(Task::draw)) out->add_values(v1::TASK_DRAW);
    if (mask.has(Task::assemble)) out->add_values(v1::TASK_ASSEMBLE);
    if (mask.has(Task::readback)) out->add_values(v1::TASK_READBACK);
}

void put(BufferMask mask, v1::BufferSet* out) {
    out->Clear();
    if (mask.has(Buffer::color)) out->add_values(v1::BUFFER_COLOR);
    if (mask.has(Buffer::depth)) out->add_values(v1::BUFFER_DEPTH);
}

void put(const Wall& wall, v1::Wall* out) {
    put(wall.bottom_left, out->mutable_bottom_left());
    put(wall.bottom_right, out->mutable_bottom_right());
    put(wall.top_left, out->mutable_top_left());
    out->set_type(wall.type == Wall::Type::hmd ? v1::WALL_TYPE_HMD : v1::WALL_TYPE_FIXED);
}

void put(const Projection& p, v1::Projection* out) {
    put(p.origin, out->mutable_origin());
    out->set_distance(unsigned_zero(p.distance));
    put(p.fov, out->mutable_fov());
    put(p.hpr, out->mutable_hpr());
}

// Every owner of a frustum has the oneof `frustum { wall; projection }`.
template <typename Message>
void put_frustum(const std::optional<Frustum>& frustum, Message* out) {
    if (!frustum) return;
    if (const Wall* wall = std::get_if<Wall>(&*frustum)) {
        put(*wall, out->mutable_wall());
    } else {
        put(std::get<Projection>(*frustum), out->mutable_projection());
    }
}

// The message spells a schedule COMPOSITING_ and its config name in capitals.
std::string message_name(Compositing compositing) {
    std::string name = compositing_name(compositing);
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    return "COMPOSITING_" + name;
}

v1::Compositing put(Compositing compositing) {
    v1::Compositing out{};
    if (!v1::Compositing_Parse(message_name(compositing), &out)) {
        throw std::logic_error("config.proto has no " + message_name(compositing));
    }
    return out;
}

void put(const SwapBarrier& b, v1::SwapBarrier* out) {
    out->set_name(b.name);
    if (b.nv_group) out->set_nv_group(b.nv_group_id);
    if (b.nv_barrier) out->set_nv_barrier(b.nv_barrier_id);
}

void put(const Connection& c, v1::Connection* out) { put(c.attributes, out->mutable_attributes()); }

void put(const Channel& c, v1::Channel* out) {
    out->set_name(c.name);
    if (c.viewport) put(*c.viewport, out->mutable_viewport());
    if (c.pixel_viewport) put(*c.pixel_viewport, out->mutable_pixel_viewport());
    put(c.attributes, out->mutable_attributes());
}

void put(const Window& w, v1::Window* out) {
    out->set_name(w.name);
    if (w.viewport) {
        if (const auto* pixels = std::get_if<PixelViewport>(&*w.viewport)) {
            put(*pixels, out->mutable_pixel_viewport());
        } else {
            put(std::get<Viewport>(*w.viewport), out->mutable_viewport());
        }
    }
    put(w.attributes, out->mutable_attributes());
    for (const Channel& c : w.channels) put(c, out->add_channels());
}

void put(const Pipe& p, v1::Pipe* out) {
    out->set_name(p.name);
    if (p.device) out->set_device(*p.device);
    if (p.port) out->set_port(*p.port);
    put(p.attributes, out->mutable_attributes());
    for (const Window& w : p.windows) put(w, out->add_windows());
}

void put(const Node& n, v1::Node* out) {
    out->set_name(n.name);
    if (n.host) out->set_host(*n.host);
    out->set_app_node(n.app_node);
    for (const Connection& c : n.connections) put(c, out->add_connections());
    put(n.attributes, out->mutable_attributes());
    for (const Pipe& p : n.pipes) put(p, out->add_pipes());
}

void put(const Observer& o, v1::Observer* out) {
    out->set_name(o.name);
    put(o.attributes, out->mutable_attributes());
}

void put(const View& v, v1::View* out) {
    out->set_name(v.name);
    if (v.observer) put(*v.observer, out->mutable_observer());
    if (v.mode)
        out->set_mode(*v.mode == View::Mode::stereo ? v1::VIEW_MODE_STEREO : v1::VIEW_MODE_MONO);
    if (v.viewport) put(*v.viewport, out->mutable_viewport());
    put_frustum(v.frustum, out);
    put(v.attributes, out->mutable_attributes());
}

void put(const Layout& l, v1::Layout* out) {
    out->set_name(l.name);
    for (const View& v : l.views) put(v, out->add_views());
}

void put(const Segment& s, v1::Segment* out) {
    out->set_name(s.name);
    if (s.channel) put(*s.channel, out->mutable_channel());
    if (s.viewport) put(*s.viewport, out->mutable_viewport());
    if (s.eyes) put(*s.eyes, out->mutable_eyes());
    put_frustum(s.frustum, out);
    if (s.swap_barrier) put(*s.swap_barrier, out->mutable_swap_barrier());
}

void put(const Canvas& c, v1::Canvas* out) {
    out->set_name(c.name);
    for (const Ref& layout : c.layouts) {
        v1::CanvasLayout* l = out->add_layouts();
        const int* index = std::get_if<int>(&layout);
        if (index && *index == layout_off) {
            l->set_off(true);
        } else if (index) {
            l->set_index(*index);
        } else {
            l->set_name(std::get<std::string>(layout));
        }
    }
    put_frustum(c.frustum, out);
    if (c.swap_barrier) put(*c.swap_barrier, out->mutable_swap_barrier());
    for (const Segment& s : c.segments) put(s, out->add_segments());
}

void put(const Frame& f, v1::Frame* out) {
    out->set_name(f.name);
    if (f.buffers) put(*f.buffers, out->mutable_buffers());
    if (f.viewport) put(*f.viewport, out->mutable_viewport());
    if (f.type)
        out->set_type(*f.type == Frame::Type::texture ? v1::FRAME_TYPE_TEXTURE
                                                      : v1::FRAME_TYPE_MEMORY);
    if (f.zoom) put(*f.zoom, out->mutable_zoom());
}

void put(const Equalizer& e, v1::Equalizer* out) {
    out->set_kind(static_cast<v1::EqualizerKind>(static_cast<int>(e.kind) + 1));
    if (e.mode) out->set_mode(static_cast<v1::EqualizerMode>(static_cast<int>(*e.mode) + 1));
    if (e.damping) out->set_damping(unsigned_zero(*e.damping));
    if (e.framerate) out->set_framerate(unsigned_zero(*e.framerate));
    if (e.tile_size) {
        out->mutable_tile_size()->set_width((*e.tile_size)[0]);
        out->mutable_tile_size()->set_height((*e.tile_size)[1]);
    }
    put(e.attributes, out->mutable_attributes());
}

void put(const Compound& c, v1::Compound* out) {
    out->set_name(c.name);
    if (c.channel) {
        if (const auto* name = std::get_if<std::string>(&*c.channel)) {
            out->set_channel_name(*name);
        } else {
            const ViewSegmentRef& v = std::get<ViewSegmentRef>(*c.channel);
            v1::ViewSegmentRef* m = out->mutable_view_segment();
            if (v.canvas) put(*v.canvas, m->mutable_canvas());
            if (v.segment) put(*v.segment, m->mutable_segment());
            if (v.layout) put(*v.layout, m->mutable_layout());
            if (v.view) put(*v.view, m->mutable_view());
        }
    }
    if (c.tasks) put(*c.tasks, out->mutable_tasks());
    if (c.buffers) put(*c.buffers, out->mutable_buffers());
    if (c.viewport) put(*c.viewport, out->mutable_viewport());
    if (c.range) {
        out->mutable_range()->set_start(unsigned_zero(c.range->start));
        out->mutable_range()->set_end(unsigned_zero(c.range->end));
    }
    if (c.eyes) put(*c.eyes, out->mutable_eyes());
    put_frustum(c.frustum, out);
    if (c.swap_barrier) put(*c.swap_barrier, out->mutable_swap_barrier());
    if (c.compositing) out->set_compositing(put(*c.compositing));
    if (c.radix) out->set_radix(*c.radix);
    for (const Frame& f : c.input_frames) put(f, out->add_input_frames());
    for (const Frame& f : c.output_frames) put(f, out->add_output_frames());
    for (const Equalizer& e : c.equalizers) put(e, out->add_equalizers());
    put(c.attributes, out->mutable_attributes());
    if (c.period) out->set_period(*c.period);
    if (c.phase) out->set_phase(*c.phase);
    if (c.pixel) {
        v1::Pixel* p = out->mutable_pixel();
        p->set_x(c.pixel->values[0]);
        p->set_y(c.pixel->values[1]);
        p->set_w(c.pixel->values[2]);
        p->set_h(c.pixel->values[3]);
    }
    if (c.subpixel) {
        out->mutable_subpixel()->set_index(c.subpixel->values[0]);
        out->mutable_subpixel()->set_size(c.subpixel->values[1]);
    }
    if (c.zoom) put(*c.zoom, out->mutable_zoom());
    for (const Compound& child : c.children) put(child, out->add_children());
}

void put(const Config& c, v1::Config* out) {
    out->set_name(c.name);
    if (c.latency) out->set_latency(*c.latency);
    put(c.attributes, out->mutable_attributes());
    for (const Node& n : c.nodes) put(n, out->add_nodes());
    for (const Observer& o : c.observers) put(o, out->add_observers());
    for (const Layout& l : c.layouts) put(l, out->add_layouts());
    for (const Canvas& cv : c.canvases) put(cv, out->add_canvases());
    for (const Compound& cp : c.compounds) put(cp, out->add_compounds());
}

// ---- message -> model -----------------------------------------------------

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

v1::ConfigFile to_proto(const ConfigFile& file) {
    v1::ConfigFile out;
    out.set_version(file.version);
    put(file.global, out.mutable_global());
    for (const Connection& c : file.server_connections) put(c, out.add_server_connections());
    for (const Config& c : file.configs) put(c, out.add_configs());
    return out;
}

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

std::string to_json(const ConfigFile& file) {
    google::protobuf::util::JsonPrintOptions options;
    options.preserve_proto_field_names = true;
    std::string json;
    const auto status = google::protobuf::util::MessageToJsonString(to_proto(file), &json, options);
    if (!status.ok())
        throw ConfigError(SourceLocation{}, "cannot write JSON: " + std::string(status.message()));
    return json;
}

ConfigFile config_from_json(std::string_view json) {
    try {
        check_json_depth(json, max_json_depth, "config JSON");
    } catch (const std::invalid_argument& e) {
        throw ConfigError(SourceLocation{}, e.what());
    }
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = false;
    v1::ConfigFile message;
    const auto status = google::protobuf::util::JsonStringToMessage(
        google::protobuf::StringPiece(json.data(), json.size()), &message, options);
    if (!status.ok())
        throw ConfigError(SourceLocation{},
                          "invalid config JSON: " + std::string(status.message()));
    return from_proto(message);
}

}  // namespace tessera::core
