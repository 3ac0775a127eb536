#include "tessera/core/frame_plan_proto.hpp"

#include <algorithm>

#include "tessera/core/color_format_proto.hpp"

namespace tessera::core {
namespace {

v1::PixelViewport message_of(const PixelViewport& v) {
    v1::PixelViewport m;
    m.set_x(v.x);
    m.set_y(v.y);
    m.set_w(v.w);
    m.set_h(v.h);
    return m;
}

v1::Eye message_of(Eye eye) {
    switch (eye) {
        case Eye::cyclop:
            return v1::EYE_CYCLOP;
        case Eye::left:
            return v1::EYE_LEFT;
        case Eye::right:
            return v1::EYE_RIGHT;
    }
    return v1::EYE_UNSPECIFIED;
}

v1::Task message_of(TaskKind kind) {
    switch (kind) {
        case TaskKind::clear:
            return v1::TASK_CLEAR;
        case TaskKind::draw:
            return v1::TASK_DRAW;
        case TaskKind::readback:
            return v1::TASK_READBACK;
        case TaskKind::assemble:
            return v1::TASK_ASSEMBLE;
    }
    return v1::TASK_UNSPECIFIED;
}

v1::CompositeOp message_of(CompositeOp op) {
    switch (op) {
        case CompositeOp::tile:
            return v1::COMPOSITE_OP_TILE;
        case CompositeOp::depth:
            return v1::COMPOSITE_OP_DEPTH;
        case CompositeOp::alpha:
            return v1::COMPOSITE_OP_ALPHA;
    }
    return v1::COMPOSITE_OP_UNSPECIFIED;
}

void add_buffers(BufferMask buffers, google::protobuf::RepeatedField<int>* out) {
    if (buffers.has(Buffer::color)) out->Add(v1::BUFFER_COLOR);
    if (buffers.has(Buffer::depth)) out->Add(v1::BUFFER_DEPTH);
}

PixelViewport read(const v1::PixelViewport& m, const std::string& where) {
    if (m.w() < 0 || m.h() < 0) {
        throw PlanMessageError(where + ": size " + std::to_string(m.w()) + "x" +
                               std::to_string(m.h()) + ", expected no negative side");
    }
    return {m.x(), m.y(), m.w(), m.h()};
}

Eye read_eye(int value, const std::string& where) {
    switch (value) {
        case v1::EYE_CYCLOP:
            return Eye::cyclop;
        case v1::EYE_LEFT:
            return Eye::left;
        case v1::EYE_RIGHT:
            return Eye::right;
        default:
            throw PlanMessageError(where + ": eye " + std::to_string(value) +
                                   ", expected CYCLOP, LEFT or RIGHT");
    }
}

TaskKind read_kind(int value, const std::string& where) {
    switch (value) {
        case v1::TASK_CLEAR:
            return TaskKind::clear;
        case v1::TASK_DRAW:
            return TaskKind::draw;
        case v1::TASK_READBACK:
            return TaskKind::readback;
        case v1::TASK_ASSEMBLE:
            return TaskKind::assemble;
        default:
            throw PlanMessageError(where + ": task kind " + std::to_string(value) +
                                   ", expected CLEAR, DRAW, READBACK or ASSEMBLE");
    }
}

CompositeOp read_op(int value, const std::string& where) {
    switch (value) {
        case v1::COMPOSITE_OP_TILE:
            return CompositeOp::tile;
        case v1::COMPOSITE_OP_DEPTH:
            return CompositeOp::depth;
        case v1::COMPOSITE_OP_ALPHA:
            return CompositeOp::alpha;
        default:
            throw PlanMessageError(where + ": composite op " + std::to_string(value) +
                                   ", expected TILE, DEPTH or ALPHA");
    }
}

BufferMask read_buffers(const google::protobuf::RepeatedField<int>& values,
                        const std::string& where) {
    BufferMask mask;
    for (int value : values) {
        if (value == v1::BUFFER_COLOR) {
            mask = mask | Buffer::color;
        } else if (value == v1::BUFFER_DEPTH) {
            mask = mask | Buffer::depth;
        } else {
            throw PlanMessageError(where + ": buffer " + std::to_string(value) +
                                   ", expected COLOR or DEPTH");
        }
    }
    return mask;
}

// Unset (a plan from before formats were planned) is what such plans
// meant: rgba8.
ColorFormat read_color_format(int value, const std::string& where) {
    if (value == v1::COLOR_FORMAT_UNSPECIFIED) return ColorFormat::rgba8;
    if (const auto format = color_format_of(value)) return *format;
    throw PlanMessageError(where + ": color format " + std::to_string(value) +
                           ", expected NONE, RGBA8, RGBA16F or RGBA32F");
}

ColorMask read_mask(const google::protobuf::RepeatedField<int>& values, const std::string& where) {
    ColorMask mask;
    for (int value : values) {
        switch (value) {
            case v1::COLOR_CHANNEL_RED:
                mask.red = true;
                break;
            case v1::COLOR_CHANNEL_GREEN:
                mask.green = true;
                break;
            case v1::COLOR_CHANNEL_BLUE:
                mask.blue = true;
                break;
            default:
                throw PlanMessageError(where + ": color channel " + std::to_string(value) +
                                       ", expected RED, GREEN or BLUE");
        }
    }
    return mask;
}

void add_mask(const ColorMask& mask, google::protobuf::RepeatedField<int>& out) {
    if (mask.red) out.Add(v1::COLOR_CHANNEL_RED);
    if (mask.green) out.Add(v1::COLOR_CHANNEL_GREEN);
    if (mask.blue) out.Add(v1::COLOR_CHANNEL_BLUE);
}

}  // namespace

Consumers frame_consumers(const FramePlan& plan) {
    Consumers consumers;
    for (const ChannelPlan& producer : plan.channels) {
        for (std::size_t t = 0; t < producer.tasks.size(); ++t) {
            const PlanTask& readback = producer.tasks[t];
            if (readback.kind != TaskKind::readback) continue;
            auto& into = consumers[{producer.channel, t}];
            for (const ChannelPlan& consumer : plan.channels) {
                const bool takes = std::any_of(
                    consumer.tasks.begin(), consumer.tasks.end(), [&](const PlanTask& task) {
                        return std::any_of(task.input_frames.begin(), task.input_frames.end(),
                                           [&](const FrameInput& in) {
                                               return in.from_channel == producer.channel &&
                                                      in.name == readback.output_frame;
                                           });
                    });
                if (takes) into.push_back(consumer.channel);
            }
        }
    }
    return consumers;
}

namespace detail {

void add_destinations(const FramePlan& plan, v1::FramePlan& message) {
    for (const Destination& d : plan.destinations) {
        auto* m = message.add_destinations();
        m->set_channel(d.channel);
        *m->mutable_size() = message_of(d.size);
        *m->mutable_pixel_viewport() = message_of(d.pixel_viewport);
        for (Eye eye : {Eye::cyclop, Eye::left, Eye::right}) {
            if (d.eyes.has(eye)) m->add_eyes(message_of(eye));
        }
        if (d.anaglyph) {
            auto* a = m->mutable_anaglyph();
            add_mask(d.anaglyph->left, *a->mutable_left_mask());
            add_mask(d.anaglyph->right, *a->mutable_right_mask());
        }
    }
}

v1::ChannelPlan to_proto(const ChannelPlan& channel, const Consumers& consumers) {
    v1::ChannelPlan m;
    m.set_channel(channel.channel);
    m.set_node(channel.node);
    m.set_pipe(channel.pipe);
    m.set_window(channel.window);
    *m.mutable_window_size() = message_of(channel.window_size);
    m.set_planes_color(core::to_proto(channel.planes_color));
    for (std::size_t t = 0; t < channel.tasks.size(); ++t) {
        const PlanTask& task = channel.tasks[t];
        auto* out = m.add_tasks();
        out->set_kind(message_of(task.kind));
        out->set_destination(task.destination);
        out->set_compound(task.compound);
        *out->mutable_pixel_viewport() = message_of(task.pixel_viewport);
        *out->mutable_destination_viewport() = message_of(task.destination_viewport);
        auto* f = out->mutable_frustum();
        f->set_left(task.frustum.left);
        f->set_right(task.frustum.right);
        f->set_bottom(task.frustum.bottom);
        f->set_top(task.frustum.top);
        f->set_near(task.frustum.near);
        f->set_far(task.frustum.far);
        for (double v : task.view_matrix) out->add_view_matrix(v);
        out->mutable_range()->set_start(task.range.start);
        out->mutable_range()->set_end(task.range.end);
        out->set_eye(message_of(task.eye));
        add_buffers(task.buffers, out->mutable_buffers());
        out->set_output_frame(task.output_frame);
        out->set_color_format(core::to_proto(task.color_format));
        for (const FrameInput& in : task.input_frames) {
            auto* i = out->add_input_frames();
            i->set_name(in.name);
            i->set_from_channel(in.from_channel);
            i->set_op(message_of(in.op));
            i->set_order(in.order);
            *i->mutable_pixel_viewport() = message_of(in.pixel_viewport);
            *i->mutable_destination_viewport() = message_of(in.destination_viewport);
            i->set_color_format(core::to_proto(in.color_format));
        }
        if (auto found = consumers.find({channel.channel, t}); found != consumers.end()) {
            for (const auto& c : found->second) out->add_consumers(c);
        }
    }
    return m;
}

}  // namespace detail

v1::FramePlan to_proto(const FramePlan& plan, const Consumers& consumers) {
    return to_proto(plan, consumers, [](const ChannelPlan&) { return true; });
}

FramePlan from_proto(const v1::FramePlan& message, Consumers* consumers) {
    FramePlan plan;
    plan.frame = message.frame();
    plan.interactive = message.interactive();
    for (int d = 0; d < message.destinations_size(); ++d) {
        const auto& m = message.destinations(d);
        const std::string where = "destinations[" + std::to_string(d) + "]";
        Destination out;
        out.channel = m.channel();
        out.size = read(m.size(), where + ".size");
        out.pixel_viewport = read(m.pixel_viewport(), where + ".pixel_viewport");
        for (int e = 0; e < m.eyes_size(); ++e) {
            out.eyes = out.eyes | read_eye(m.eyes(e), where + ".eyes");
        }
        if (m.has_anaglyph()) {
            out.anaglyph =
                Anaglyph{read_mask(m.anaglyph().left_mask(), where + ".anaglyph.left_mask"),
                         read_mask(m.anaglyph().right_mask(), where + ".anaglyph.right_mask")};
        }
        plan.destinations.push_back(std::move(out));
    }
    for (int c = 0; c < message.channels_size(); ++c) {
        const auto& m = message.channels(c);
        const std::string where = "channels[" + std::to_string(c) + "]";
        if (m.channel().empty()) throw PlanMessageError(where + ".channel: empty");
        ChannelPlan channel;
        channel.channel = m.channel();
        channel.node = m.node();
        channel.pipe = m.pipe();
        channel.window = m.window();
        channel.window_size = read(m.window_size(), where + ".window_size");
        channel.planes_color = read_color_format(m.planes_color(), where + ".planes_color");
        for (int t = 0; t < m.tasks_size(); ++t) {
            const auto& tm = m.tasks(t);
            const std::string at = where + ".tasks[" + std::to_string(t) + "]";
            PlanTask task;
            task.kind = read_kind(tm.kind(), at + ".kind");
            task.destination = tm.destination();
            if (task.destination < 0 || task.destination >= message.destinations_size()) {
                throw PlanMessageError(at + ".destination: " + std::to_string(task.destination) +
                                       ", expected an index below " +
                                       std::to_string(message.destinations_size()));
            }
            task.compound = tm.compound();
            task.pixel_viewport = read(tm.pixel_viewport(), at + ".pixel_viewport");
            task.destination_viewport =
                read(tm.destination_viewport(), at + ".destination_viewport");
            const auto& f = tm.frustum();
            task.frustum = {f.left(), f.right(), f.bottom(), f.top(), f.near(), f.far()};
            if (tm.view_matrix_size() != 16) {
                throw PlanMessageError(at +
                                       ".view_matrix: " + std::to_string(tm.view_matrix_size()) +
                                       " values, expected 16");
            }
            std::copy(tm.view_matrix().begin(), tm.view_matrix().end(), task.view_matrix.begin());
            task.range = {tm.range().start(), tm.range().end()};
            task.eye = read_eye(tm.eye(), at + ".eye");
            task.buffers = read_buffers(tm.buffers(), at + ".buffers");
            task.output_frame = tm.output_frame();
            task.color_format = read_color_format(tm.color_format(), at + ".color_format");
            for (int i = 0; i < tm.input_frames_size(); ++i) {
                const auto& im = tm.input_frames(i);
                const std::string in_at = at + ".input_frames[" + std::to_string(i) + "]";
                FrameInput in;
                in.name = im.name();
                in.from_channel = im.from_channel();
                in.op = read_op(im.op(), in_at + ".op");
                in.order = im.order();
                in.pixel_viewport = read(im.pixel_viewport(), in_at + ".pixel_viewport");
                in.destination_viewport =
                    read(im.destination_viewport(), in_at + ".destination_viewport");
                in.color_format = read_color_format(im.color_format(), in_at + ".color_format");
                task.input_frames.push_back(std::move(in));
            }
            if (consumers && task.kind == TaskKind::readback) {
                auto& into = (*consumers)[{channel.channel, std::size_t(t)}];
                into.assign(tm.consumers().begin(), tm.consumers().end());
            }
            channel.tasks.push_back(std::move(task));
        }
        plan.channels.push_back(std::move(channel));
    }
    return plan;
}

}  // namespace tessera::core
