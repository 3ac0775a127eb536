#include "tessera/core/frame_plan_text.hpp"

#include <iomanip>
#include <sstream>

#include "tessera/core/frame_plan_json.hpp"

namespace tessera::core {

namespace {

std::ostream& operator<<(std::ostream& out, const PixelViewport& pv) {
    return out << '[' << pv.x << ' ' << pv.y << ' ' << pv.w << ' ' << pv.h << ']';
}

std::string buffer_names(BufferMask mask) {
    std::string names;
    if (mask.has(Buffer::color)) names += "color";
    if (mask.has(Buffer::depth)) names += names.empty() ? "depth" : " depth";
    return names.empty() ? "none" : names;
}

void print_task(std::ostream& out, const PlanTask& task) {
    out << "  " << std::left << std::setw(9) << task_name(task.kind) << std::right
        << task.pixel_viewport << " -> " << task.destination_viewport << "  " << eye_name(task.eye)
        << "  range [" << task.range.start << ' ' << task.range.end << "]  "
        << buffer_names(task.buffers);
    switch (task.kind) {
        case TaskKind::draw: {
            const PlanFrustum& f = task.frustum;
            out << "  frustum [" << f.left << ' ' << f.right << ' ' << f.bottom << ' ' << f.top
                << ' ' << f.near << ' ' << f.far << ']';
            break;
        }
        case TaskKind::readback:
            out << "  => \"" << task.output_frame << '"';
            if (task.color_format != ColorFormat::rgba8) out << ' ' << to_string(task.color_format);
            break;
        case TaskKind::assemble:
            out << "  <=";
            for (const FrameInput& input : task.input_frames) {
                out << (&input == &task.input_frames.front() ? " " : ", ") << '"' << input.name
                    << "\" from " << input.from_channel << ' ' << op_name(input.op) << " #"
                    << input.order;
            }
            break;
        case TaskKind::clear:
            break;
    }
    out << "  (compound " << task.compound << ")\n";
}

}  // namespace

std::string frame_plan_text(const FramePlan& plan) {
    std::ostringstream out;
    out << std::setprecision(6);
    out << "frame " << plan.frame << '\n';
    for (std::size_t i = 0; i < plan.destinations.size(); ++i) {
        const Destination& destination = plan.destinations[i];
        out << "destination " << i << ": " << destination.channel << ' ' << destination.size.w
            << 'x' << destination.size.h << " at " << destination.pixel_viewport;
        if (const auto& a = destination.anaglyph) {
            const auto channels = [](const ColorMask& m) {
                std::string s = "[";
                if (m.red) s += " red";
                if (m.green) s += " green";
                if (m.blue) s += " blue";
                return s + " ]";
            };
            out << "  anaglyph left " << channels(a->left) << " right " << channels(a->right);
        }
        out << '\n';
    }
    for (const ChannelPlan& channel : plan.channels) {
        out << "channel " << channel.channel << "  node " << channel.node << "  pipe "
            << channel.pipe << "  window " << channel.window << ' ' << channel.window_size.w << 'x'
            << channel.window_size.h;
        if (channel.planes_color != ColorFormat::rgba8) {
            out << "  planes " << to_string(channel.planes_color);
        }
        out << '\n';
        for (const PlanTask& task : channel.tasks) print_task(out, task);
    }
    for (std::size_t i = 0; i < plan.swap_barriers.size(); ++i) {
        out << "swap barrier " << i << ':';
        for (const std::string& channel : plan.swap_barriers[i]) out << ' ' << channel;
        out << '\n';
    }
    return out.str();
}

}  // namespace tessera::core
