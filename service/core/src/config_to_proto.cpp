// The config model written as its message (api/tessera/v1/config.proto).
#include <stdexcept>
#include <string>

#include "config_message_names.hpp"
#include "tessera/core/config_json.hpp"

namespace tessera::core {

namespace {

using detail::message_name;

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

}  // namespace

v1::ConfigFile to_proto(const ConfigFile& file) {
    v1::ConfigFile out;
    out.set_version(file.version);
    put(file.global, out.mutable_global());
    for (const Connection& c : file.server_connections) put(c, out.add_server_connections());
    for (const Config& c : file.configs) put(c, out.add_configs());
    return out;
}

}  // namespace tessera::core
