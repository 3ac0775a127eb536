#include <string>
#include <vector>

#include "number_text.hpp"
#include "tessera/core/print.hpp"
#include "tessera/core/sort_last_schedule.hpp"

namespace tessera::core {

namespace {

std::string number(double value) { return detail::number_text(value); }

std::string quoted(const std::string& text) {
    std::string out = "\"";
    for (char c : text) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
    }
    return out + "\"";
}

template <typename Values>
std::string list(const Values& values) {
    std::string out = "[";
    for (const auto& value : values) {
        out += ' ';
        out += number(static_cast<double>(value));
    }
    out += " ]";
    return out;
}

std::string list(const Vec3& v) { return list(std::array<double, 3>{v.x, v.y, v.z}); }
std::string list(const Viewport& v) { return list(std::array<double, 4>{v.x, v.y, v.w, v.h}); }

std::string pixels(const PixelViewport& v) { return list(std::array<int, 4>{v.x, v.y, v.w, v.h}); }

std::string ref(const Ref& value) {
    if (const int* index = std::get_if<int>(&value)) return std::to_string(*index);
    return quoted(std::get<std::string>(value));
}

template <typename E>
std::string flags(Mask<E> mask, std::initializer_list<std::pair<E, const char*>> names) {
    std::string out = "[";
    for (const auto& [flag, name] : names) {
        if (mask.has(flag)) out += std::string(" ") + name;
    }
    return out + " ]";
}

std::string eyes(EyeMask mask) {
    return flags(mask, {{Eye::cyclop, "CYCLOP"}, {Eye::left, "LEFT"}, {Eye::right, "RIGHT"}});
}
std::string tasks(TaskMask mask) {
    return flags(mask, {{Task::clear, "CLEAR"},
                        {Task::draw, "DRAW"},
                        {Task::assemble, "ASSEMBLE"},
                        {Task::readback, "READBACK"}});
}
std::string buffers(BufferMask mask) {
    return flags(mask, {{Buffer::color, "COLOR"}, {Buffer::depth, "DEPTH"}});
}

class Printer {
public:
    std::string file(const ConfigFile& file) {
        if (!file.version.empty()) {
            line("#Equalizer " + file.version + " ascii");
            line("");
        }
        if (!file.global.empty()) {
            attributes("global", file.global);
            line("");
        }
        open("server");
        for (const Connection& c : file.server_connections) connection(c);
        for (const Config& c : file.configs) config(c);
        close();
        return std::move(out_);
    }

private:
    void line(const std::string& text) {
        if (!text.empty()) out_.append(static_cast<std::size_t>(depth_) * 4, ' ');
        out_ += text;
        out_ += '\n';
    }
    void open(const std::string& keyword) {
        line(keyword);
        line("{");
        ++depth_;
    }
    void close() {
        --depth_;
        line("}");
    }
    // Short leaf blocks on one line: `outputframe { name "f" }`.
    void inline_block(const std::string& keyword, const std::vector<std::string>& items) {
        std::string text = keyword + " {";
        for (const std::string& item : items) text += " " + item;
        line(text + (items.empty() ? "}" : " }"));
    }
    void attributes(const std::string& keyword, const std::vector<Attribute>& values) {
        open(keyword);
        for (const Attribute& a : values) line(a.name + " " + a.value);
        close();
    }
    void attributes(const std::vector<Attribute>& values) {
        if (!values.empty()) attributes("attributes", values);
    }
    void name(const std::string& value) {
        if (!value.empty()) line("name " + quoted(value));
    }

    void connection(const Connection& c) {
        std::vector<std::string> items;
        for (const Attribute& a : c.attributes) items.push_back(a.name + " " + a.value);
        inline_block("connection", items);
    }

    void config(const Config& c) {
        open("config");
        name(c.name);
        if (c.latency) line("latency " + std::to_string(*c.latency));
        attributes(c.attributes);
        for (const Node& n : c.nodes) node(n);
        for (const Observer& o : c.observers) observer(o);
        for (const Layout& l : c.layouts) layout(l);
        for (const Canvas& cv : c.canvases) canvas(cv);
        for (const Compound& cp : c.compounds) compound(cp);
        close();
    }

    void node(const Node& n) {
        open(n.app_node ? "appNode" : "node");
        name(n.name);
        if (n.host) line("host " + quoted(*n.host));
        for (const Connection& c : n.connections) connection(c);
        attributes(n.attributes);
        for (const Pipe& p : n.pipes) pipe(p);
        close();
    }

    void pipe(const Pipe& p) {
        open("pipe");
        name(p.name);
        if (p.device) line("device " + std::to_string(*p.device));
        if (p.port) line("port " + std::to_string(*p.port));
        attributes(p.attributes);
        for (const Window& w : p.windows) window(w);
        close();
    }

    void window(const Window& w) {
        open("window");
        name(w.name);
        if (w.viewport) {
            if (const auto* p = std::get_if<PixelViewport>(&*w.viewport)) {
                line("viewport " + pixels(*p));
            } else {
                line("viewport " + list(std::get<Viewport>(*w.viewport)));
            }
        }
        attributes(w.attributes);
        for (const Channel& c : w.channels) channel(c);
        close();
    }

    void channel(const Channel& c) {
        open("channel");
        name(c.name);
        if (c.viewport) line("viewport " + list(*c.viewport));
        if (c.pixel_viewport) line("viewport " + pixels(*c.pixel_viewport));
        attributes(c.attributes);
        close();
    }

    void observer(const Observer& o) {
        std::vector<std::string> items;
        if (!o.name.empty()) items.push_back("name " + quoted(o.name));
        for (const Attribute& a : o.attributes) items.push_back(a.name + " " + a.value);
        inline_block("observer", items);
    }

    void frustum(const Frustum& f) {
        if (const Wall* wall = std::get_if<Wall>(&f)) {
            open("wall");
            line("bottom_left " + list(wall->bottom_left));
            line("bottom_right " + list(wall->bottom_right));
            line("top_left " + list(wall->top_left));
            if (wall->type == Wall::Type::hmd) line("type HMD");
            close();
        } else {
            const Projection& p = std::get<Projection>(f);
            open("projection");
            line("origin " + list(p.origin));
            line("distance " + number(p.distance));
            line("fov " + list(p.fov));
            line("hpr " + list(p.hpr));
            close();
        }
    }

    void layout(const Layout& l) {
        open("layout");
        name(l.name);
        for (const View& v : l.views) view(v);
        close();
    }

    void view(const View& v) {
        open("view");
        name(v.name);
        if (v.observer) line("observer " + ref(*v.observer));
        if (v.mode)
            line(std::string("mode ") + (*v.mode == View::Mode::stereo ? "STEREO" : "MONO"));
        if (v.viewport) line("viewport " + list(*v.viewport));
        if (v.frustum) frustum(*v.frustum);
        attributes(v.attributes);
        close();
    }

    void swap_barrier(const SwapBarrier& b) {
        std::vector<std::string> items;
        if (!b.name.empty()) items.push_back("name " + quoted(b.name));
        if (b.nv_group) items.push_back("NV_group " + std::to_string(b.nv_group_id));
        if (b.nv_barrier) items.push_back("NV_barrier " + std::to_string(b.nv_barrier_id));
        inline_block("swapbarrier", items);
    }

    void canvas(const Canvas& c) {
        open("canvas");
        name(c.name);
        for (const Ref& l : c.layouts) {
            const int* index = std::get_if<int>(&l);
            line("layout " + (index && *index == layout_off ? std::string("OFF") : ref(l)));
        }
        if (c.frustum) frustum(*c.frustum);
        if (c.swap_barrier) swap_barrier(*c.swap_barrier);
        for (const Segment& s : c.segments) segment(s);
        close();
    }

    void segment(const Segment& s) {
        open("segment");
        name(s.name);
        if (s.channel) line("channel " + ref(*s.channel));
        if (s.viewport) line("viewport " + list(*s.viewport));
        if (s.eyes) line("eye " + eyes(*s.eyes));
        if (s.frustum) frustum(*s.frustum);
        if (s.swap_barrier) swap_barrier(*s.swap_barrier);
        close();
    }

    void channel_ref(const ChannelRef& c) {
        if (const auto* name = std::get_if<std::string>(&c)) {
            line("channel " + quoted(*name));
            return;
        }
        const ViewSegmentRef& v = std::get<ViewSegmentRef>(c);
        std::string text = "channel (";
        if (v.canvas) text += " canvas " + ref(*v.canvas);
        if (v.segment) text += " segment " + ref(*v.segment);
        if (v.layout) text += " layout " + ref(*v.layout);
        if (v.view) text += " view " + ref(*v.view);
        line(text + " )");
    }

    void frame(const std::string& keyword, const Frame& f) {
        std::vector<std::string> items;
        if (!f.name.empty()) items.push_back("name " + quoted(f.name));
        if (f.buffers) items.push_back("buffer " + buffers(*f.buffers));
        if (f.viewport) items.push_back("viewport " + list(*f.viewport));
        if (f.type)
            items.push_back(std::string("type ") +
                            (*f.type == Frame::Type::texture ? "texture" : "memory"));
        if (f.zoom) items.push_back("zoom " + list(*f.zoom));
        inline_block(keyword, items);
    }

    void equalizer(const Equalizer& e) {
        static constexpr const char* kinds[] = {
            "load_equalizer", "tree_equalizer",    "view_equalizer", "framerate_equalizer",
            "DFR_equalizer",  "monitor_equalizer", "tile_equalizer"};
        static constexpr const char* modes[] = {"2D", "DB", "HORIZONTAL", "VERTICAL"};
        std::vector<std::string> items;
        if (e.mode) items.push_back(std::string("mode ") + modes[static_cast<int>(*e.mode)]);
        if (e.damping) items.push_back("damping " + number(*e.damping));
        if (e.framerate) items.push_back("framerate " + number(*e.framerate));
        if (e.tile_size) items.push_back("size " + list(*e.tile_size));
        for (const Attribute& a : e.attributes) items.push_back(a.name + " " + a.value);
        inline_block(kinds[static_cast<int>(e.kind)], items);
    }

    void compound(const Compound& c) {
        open("compound");
        name(c.name);
        if (c.channel) channel_ref(*c.channel);
        if (c.tasks) line("task " + tasks(*c.tasks));
        if (c.buffers) line("buffer " + buffers(*c.buffers));
        if (c.eyes) line("eye " + eyes(*c.eyes));
        if (c.viewport) line("viewport " + list(*c.viewport));
        if (c.range) line("range " + list(std::array<double, 2>{c.range->start, c.range->end}));
        if (c.period) line("period " + std::to_string(*c.period));
        if (c.phase) line("phase " + std::to_string(*c.phase));
        if (c.pixel) line("pixel " + list(c.pixel->values));
        if (c.subpixel)
            line("subpixel " +
                 list(std::array<int, 2>{c.subpixel->values[0], c.subpixel->values[1]}));
        if (c.zoom) line("zoom " + list(*c.zoom));
        if (c.frustum) frustum(*c.frustum);
        if (c.swap_barrier) swap_barrier(*c.swap_barrier);
        if (c.compositing)
            line(std::string("compositing ") + compositing_name(*c.compositing) +
                 (c.radix ? " " + std::to_string(*c.radix) : ""));
        attributes(c.attributes);
        for (const Equalizer& e : c.equalizers) equalizer(e);
        for (const Compound& child : c.children) compound(child);
        for (const Frame& f : c.input_frames) frame("inputframe", f);
        for (const Frame& f : c.output_frames) frame("outputframe", f);
        close();
    }

    std::string out_;
    int depth_ = 0;
};

}  // namespace

std::string print_config(const ConfigFile& file) { return Printer().file(file); }

}  // namespace tessera::core
