#include "tessera/core/planner.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>
#include <variant>

#include "channel_index.hpp"
#include "compositing.hpp"
#include "destination.hpp"
#include "held_slabs.hpp"
#include "plan_node.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/frustum.hpp"
#include "tessera/core/initial_splits.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/core/routing.hpp"
#include "tessera/core/tiling.hpp"
#include "unsupported.hpp"

namespace tessera::core {

namespace {

using plan_tree::already_cleared;
using plan_tree::asks_no_task;
using plan_tree::clipped_region;
using plan_tree::in_window;
using plan_tree::inherit_phase;
using plan_tree::Node;

constexpr Eye eye_order[] = {Eye::cyclop, Eye::left, Eye::right};

struct DestinationInfo {
    ResolvedDestination resolved;
    PixelViewport size;
    const Compound* compound = nullptr;  // the destination's root
    // Its root draws no eye the destination shows: a compound for another
    // mode of its view (a CYCLOP compound of a STEREO view).
    bool other_mode = false;
    std::optional<Anaglyph> anaglyph;
};

struct Producer {
    const Node* node;
    const Frame* frame;
    BufferMask buffers;
    PixelViewport region;
    bool blended = false;  // some assemble takes it by alpha
};

// What a frame's color is read back and carried in. A blend does
// arithmetic on every slab's color, and a slab read back as rgba8 is
// rounded before it: each adds up to half a level, and a volume over 2 to
// 8 slabs came out up to 3 levels off one window's picture. Blended
// frames go in half floats (11 significant bits: under a sixteenth of a
// level of rounding), which keep the composite within a level of one
// window's (tests/unit/render/pipeline_test.cpp), and within a level over
// 64 slabs carried round after round (docs/accuracy_vs_time.md), for twice
// the bytes of rgba8. Tiles and depth frames copy pixels and lose nothing
// in the window's own planes.
ColorFormat frame_color(const Producer& producer) {
    if (!producer.buffers.has(Buffer::color)) return ColorFormat::none;
    const ColorFormat planes = producer.node->channel->planes_color;
    return producer.blended ? wider(planes, ColorFormat::rgba16f) : planes;
}

class Planner {
public:
    Planner(const Config& config, const PlanRequest& request)
        : config_(config), request_(request), channels_(config, request) {
        camera_ = request.camera ? look_at(request.camera->position, request.camera->focal_point,
                                           request.camera->view_up)
                                 : identity_matrix();
        viewer_ = request.camera ? request.camera->position : Vec3{};
    }

    FramePlan plan() {
        if (!(request_.near > 0 && request_.far > request_.near)) {
            throw std::invalid_argument("plan_frame: expected 0 < near < far, got near " +
                                        std::to_string(request_.near) + " far " +
                                        std::to_string(request_.far));
        }
        std::vector<Node> trees;
        for (std::size_t i = 0; i < config_.compounds.size(); ++i) {
            Compound compound = config_.compounds[i];
            refuse_unsupported(compound);
            const std::string path = std::to_string(i);
            std::vector<int> indices{static_cast<int>(i)};
            apply_usage(compound, path, request_.usage);
            apply_splits(compound, indices, request_.splits, request_.usage);
            expand_compositing(compound, std::nullopt, path, path, owners_);
            planned_.push_back(std::move(compound));
        }
        for (Compound& compound :
             implicit_compounds(config_, channels_, named_destinations(config_))) {
            planned_.push_back(std::move(compound));
        }
        for (std::size_t i = 0; i < planned_.size(); ++i) {
            const std::string path = std::to_string(i);
            if (auto node = resolve(planned_[i], nullptr, path, path)) {
                check_frames(*node);
                join_barriers(*node);
                trees.push_back(std::move(*node));
            }
        }
        for (const Eye eye : eye_order) {
            for (const Node& tree : trees) plan_eye(tree, eye);
        }
        return finish();
    }

private:
    // ---- inheritance ----------------------------------------------------

    std::optional<Node> resolve(const Compound& compound, const Node* parent, std::string path,
                                const std::string& planned_path) {
        Node node;
        node.compound = &compound;
        node.path = std::move(path);
        node.buffers =
            compound.buffers.value_or(parent ? parent->buffers : BufferMask(Buffer::color));
        node.eyes = compound.eyes.value_or(parent ? parent->eyes
                                                  : EyeMask(Eye::cyclop) | Eye::left | Eye::right);
        node.range = parent ? parent->range : Range{};
        if (compound.range) {
            const double span = node.range.end - node.range.start;
            node.range = {node.range.start + compound.range->start * span,
                          node.range.start + compound.range->end * span};
        }
        inherit_stereo(node, compound, parent);
        node.swap_barrier = compound.swap_barrier ? compound.swap_barrier
                            : parent              ? parent->swap_barrier
                                                  : std::nullopt;
        node.barrier_scope = parent ? parent->barrier_scope : "compound:" + node.path;
        if (compound.swap_barrier) node.barrier_scope = "compound:" + node.path;
        node.tasks = compound.tasks.value_or(
            compound.children.empty() ? all_tasks()
                                      : TaskMask(Task::clear) | Task::assemble | Task::readback);
        inherit_phase(node, compound, parent, request_.frame);

        const bool in_group = parent == nullptr || parent->channel == nullptr;
        if (in_group && !compound.channel) {
            // A compound without a channel groups destinations, each child
            // with a channel being one.
            node.tasks = TaskMask();
            if (compound.frustum) {
                throw UnsupportedError(compound.where,
                                       "wall or projection on a compound without a channel");
            }
            resolve_children(node, compound, planned_path);
            return node;
        }
        if (in_group) {
            if (node.period != 1) {
                // What a destination shows must be there every frame; the
                // compounds below it take turns drawing it.
                throw ConfigError(compound.where,
                                  "period " + std::to_string(node.period) +
                                      " on a destination compound: a destination shows every "
                                      "frame; give the compounds below it the period and phase "
                                      "(DPlex)");
            }
            if (!start_destination(node, compound)) return std::nullopt;
        } else {
            inherit_placement(node, compound, *parent);
        }
        resolve_children(node, compound, planned_path);
        return node;
    }

    void resolve_children(Node& node, const Compound& compound, const std::string& planned_path) {
        const bool owner = owners_.contains(planned_path);
        for (std::size_t i = 0; i < compound.children.size(); ++i) {
            const std::string index = "/" + std::to_string(i);
            auto child = resolve(compound.children[i], &node, owner ? node.path : node.path + index,
                                 planned_path + index);
            if (child) node.children.push_back(std::move(*child));
        }
    }

    // A compound with a channel under no other: the root of a destination.
    bool start_destination(Node& node, const Compound& compound) {
        auto resolved = resolve_destination(config_, channels_, compound);
        if (!resolved) return false;
        const PixelViewport size{0, 0, resolved->pixel_viewport.w, resolved->pixel_viewport.h};
        if (size.empty()) {
            throw ConfigError(
                compound.channel_where,
                "destination channel " + resolved->channel->channel + " has no pixels");
        }
        node.destination = static_cast<int>(destinations_.size());
        node.channel = resolved->channel;
        node.viewport = compound.viewport.value_or(Viewport{});
        node.region = pixels_of(size, node.viewport, compound.where);
        node.shift_x = resolved->pixel_viewport.x;
        node.shift_y = resolved->pixel_viewport.y;
        node.eyes = node.eyes & resolved->eyes;
        if (compound.frustum) {
            node.wall = wall_of(*compound.frustum, compound.where);
            node.wall_region = node.region;
        } else {
            // A destination without any wall gets Equalizer's default one.
            node.wall = resolved->wall.value_or(Wall{});
            node.wall_region = size;
        }
        if (!compound.swap_barrier && resolved->swap_barrier) {
            node.swap_barrier = resolved->swap_barrier;
            node.barrier_scope = resolved->barrier_scope;
        }
        destinations_.push_back({std::move(*resolved), size, &compound, node.eyes.empty(),
                                 anaglyph_of(node.stereo, node.eyes)});
        return true;
    }

    void inherit_placement(Node& node, const Compound& compound, const Node& parent) {
        node.destination = parent.destination;
        node.eyes =
            node.eyes & destinations_[static_cast<std::size_t>(parent.destination)].resolved.eyes;
        if (compound.channel) {
            const auto* name = std::get_if<std::string>(&*compound.channel);
            if (!name) {
                throw UnsupportedError(compound.channel_where,
                                       "view/segment channel below the destination compound");
            }
            node.channel = &channels_.find(*name, compound.channel_where);
        } else {
            node.channel = parent.channel;
        }
        const PixelViewport& size = destination_size(node);
        node.viewport =
            compound.viewport ? compose(parent.viewport, *compound.viewport) : parent.viewport;
        node.region = pixels_of(size, node.viewport, compound.where);
        if (node.channel == parent.channel) {
            node.shift_x = parent.shift_x;
            node.shift_y = parent.shift_y;
        } else {
            // A source channel renders its part of the destination at its own
            // origin, at the destination's resolution; the frames it sends
            // carry where the pixels belong.
            node.shift_x = node.channel->pixel_viewport.x - node.region.x;
            node.shift_y = node.channel->pixel_viewport.y - node.region.y;
        }
        if (compound.frustum) {
            node.wall = wall_of(*compound.frustum, compound.where);
            node.wall_region = node.region;
        } else {
            node.wall = parent.wall;
            node.wall_region = parent.wall_region;
        }
    }

    // A viewport beyond its parent is the validator's to report; planning an
    // unvalidated config still names the place.
    static PixelViewport pixels_of(const PixelViewport& size, const Viewport& fraction,
                                   const SourceLocation& where) {
        try {
            return apply_viewport(size, fraction);
        } catch (const std::invalid_argument& error) {
            throw ConfigError(where, std::string("viewport: ") + error.what());
        }
    }

    Wall wall_of(const Frustum& frustum, const SourceLocation& where) const {
        try {
            if (const auto* projection = std::get_if<Projection>(&frustum)) {
                return tessera::core::wall_of(*projection);
            }
        } catch (const std::invalid_argument& error) {
            throw ConfigError(where, std::string("projection: ") + error.what());
        }
        return std::get<Wall>(frustum);
    }

    const PixelViewport& destination_size(const Node& node) const {
        return destinations_[static_cast<std::size_t>(node.destination)].size;
    }

    // Pixels that are drawn, read back or assembled must lie in the channel;
    // a compound that only clears may be larger than its channel (a channel
    // that renders half of it keeps the transfer small), and clears only
    // what its channel has.
    void check_fits(const Node& node, const PixelViewport& region,
                    const SourceLocation& where) const {
        const PixelViewport& channel = node.channel->pixel_viewport;
        const PixelViewport pixels = in_window(node, region);
        if (pixels.x + pixels.w > channel.x + channel.w ||
            pixels.y + pixels.h > channel.y + channel.h) {
            throw ConfigError(where, "channel " + node.channel->channel + " is " +
                                         std::to_string(channel.w) + "x" +
                                         std::to_string(channel.h) + " pixels, too small for its " +
                                         std::to_string(region.w) + "x" + std::to_string(region.h) +
                                         " part of the destination");
        }
    }

    // ---- frames ---------------------------------------------------------

    bool renders(const Node& node, Eye eye) const {
        return node.active && node.channel && node.eyes.has(eye);
    }

    void collect_producers(const Node& node, Eye eye,
                           std::map<std::string, Producer>& producers) const {
        if (renders(node, eye) && node.tasks.has(Task::readback)) {
            for (const Frame& frame : node.compound->output_frames) {
                const std::string name = frame_name(node, frame);
                const Viewport fraction =
                    frame.viewport ? compose(node.viewport, *frame.viewport) : node.viewport;
                Producer producer{&node, &frame, frame.buffers.value_or(node.buffers),
                                  pixels_of(destination_size(node), fraction, frame.where)};
                if (!producers.emplace(name, producer).second) {
                    throw ConfigError(frame.where, "duplicate output frame \"" + name + "\"");
                }
            }
        }
        for (const Node& child : node.children) collect_producers(child, eye, producers);
    }

    // A frame drawn on the consumer's own channel, at the place the consumer
    // shows it, is there already: it needs no readback and no assemble.
    static bool in_place(const Producer& producer, const Node& consumer) {
        return producer.node->channel == consumer.channel &&
               producer.node->shift_x == consumer.shift_x &&
               producer.node->shift_y == consumer.shift_y;
    }

    // The frames some assemble takes for `eye`, by name, with their producer.
    void collect_consumers(const Node& node, Eye eye,
                           const std::map<std::string, Producer>& producers,
                           std::map<std::string, Producer>& consumed) const {
        if (renders(node, eye) && node.tasks.has(Task::assemble)) {
            for (const Frame& frame : node.compound->input_frames) {
                const auto producer = producers.find(frame_name(node, frame));
                // The producer may not render this eye (a left-eye-only pass).
                if (producer == producers.end() || in_place(producer->second, node)) continue;
                auto taken = consumed.insert(*producer).first;
                const Producer& p = producer->second;
                if (composite_op(p.node->range, node.range, p.buffers) == CompositeOp::alpha) {
                    taken->second.blended = true;
                }
            }
        }
        for (const Node& child : node.children) collect_consumers(child, eye, producers, consumed);
    }

    // ---- tasks ----------------------------------------------------------

    PlanTask make_task(const Node& node, TaskKind kind, Eye eye,
                       const PixelViewport& region) const {
        PlanTask task;
        task.kind = kind;
        task.destination = node.destination;
        task.compound = node.path;
        task.pixel_viewport = in_window(node, region);
        task.destination_viewport = region;
        task.range = node.range;
        task.eye = eye;
        task.buffers = node.buffers;
        const auto& destination =
            destinations_[static_cast<std::size_t>(node.destination)].resolved;
        Wall wall = node.wall;
        if (wall.type == Wall::Type::hmd) {
            wall.bottom_left = transform_point(request_.head, wall.bottom_left);
            wall.bottom_right = transform_point(request_.head, wall.bottom_right);
            wall.top_left = transform_point(request_.head, wall.top_left);
        }
        try {
            const EyeFrustum whole =
                eye_frustum(wall, eye_position(eye, destination.eye_base, request_.head),
                            request_.near, request_.far);
            task.frustum = sub_frustum(whole.frustum, node.wall_region, region);
            task.view_matrix = multiply(whole.view_matrix, camera_);
        } catch (const std::exception& error) {
            throw ConfigError(node.compound->where, std::string("frustum: ") + error.what());
        }
        return task;
    }

    // A compound that names a swap barrier joins it with its channel's
    // window even when it has no task (`task [ ] swapbarrier { }`).
    void join_barriers(const Node& node) {
        if (!node.active) return;
        if (node.channel && node.compound->swap_barrier) join_barrier(node);
        for (const Node& child : node.children) join_barriers(child);
    }

    void emit(const Node& node, PlanTask task) {
        auto& tasks = channel_tasks_[node.channel->index];
        if (task.kind == TaskKind::clear) held_.cleared(node.channel->index, task.eye);
        if (task.kind == TaskKind::draw) held_.drew(node.channel->index, task.eye, task.range);
        if (task.kind != TaskKind::clear || !already_cleared(tasks, task)) {
            tasks.push_back(std::move(task));
        }
        if (node.swap_barrier) join_barrier(node);
    }

    void join_barrier(const Node& node) {
        const std::string key = node.swap_barrier->name.empty()
                                    ? "unnamed:" + node.barrier_scope
                                    : "named:" + node.swap_barrier->name;
        auto [entry, added] = barrier_index_.emplace(key, barriers_.size());
        if (added) barriers_.emplace_back();
        auto& members = barriers_[entry->second];
        if (std::find(members.begin(), members.end(), node.channel->channel) == members.end()) {
            members.push_back(node.channel->channel);
        }
    }

    void plan_eye(const Node& tree, Eye eye) {
        std::map<std::string, Producer> producers;
        std::map<std::string, Producer> consumed;
        collect_producers(tree, eye, producers);
        collect_consumers(tree, eye, producers, consumed);
        emit_tasks(tree, eye, consumed);
    }

    // Equalizer's execution order: a compound clears and draws, its children
    // do their work, then it assembles its inputs and reads back its outputs.
    void emit_tasks(const Node& node, Eye eye, const std::map<std::string, Producer>& consumed) {
        const bool active = renders(node, eye);
        if (active && node.tasks.has(Task::clear)) {
            const PixelViewport region = clipped_region(node);
            if (!region.empty()) emit(node, make_task(node, TaskKind::clear, eye, region));
        }
        if (active && node.tasks.has(Task::draw)) {
            check_fits(node, node.region, node.compound->where);
            emit(node, make_task(node, TaskKind::draw, eye, node.region));
        }
        for (const Node& child : node.children) emit_tasks(child, eye, consumed);
        if (!active) return;
        if (node.tasks.has(Task::assemble)) emit_assemble(node, eye, consumed);
        if (node.tasks.has(Task::readback)) {
            for (const Frame& frame : node.compound->output_frames) {
                const std::string name = frame_name(node, frame);
                // A frame no compound takes for this eye is not read back.
                const auto found = consumed.find(name);
                if (found == consumed.end() || found->second.frame != &frame) continue;
                const Producer& producer = found->second;
                check_fits(node, producer.region, frame.where);
                PlanTask task = make_task(node, TaskKind::readback, eye, producer.region);
                task.buffers = request_.destination_depth ? producer.buffers | Buffer::depth
                                                          : producer.buffers;
                task.output_frame = name;
                task.color_format = frame_color(producer);
                emit(node, std::move(task));
            }
        }
    }

    void emit_assemble(const Node& node, Eye eye,
                       const std::map<std::string, Producer>& producers) {
        std::vector<RoutedInput> inputs;
        for (const Frame& frame : node.compound->input_frames) {
            const std::string name = frame_name(node, frame);
            const auto producer = producers.find(name);
            if (producer == producers.end() || in_place(producer->second, node)) continue;
            RoutedInput routed;
            routed.input.name = name;
            routed.input.from_channel = producer->second.node->channel->channel;
            routed.input.op =
                composite_op(producer->second.node->range, node.range, producer->second.buffers);
            routed.input.color_format = frame_color(producer->second);
            PixelViewport region = producer->second.region;
            if (producer->second.node->destination != node.destination) {
                // A frame from another destination (an off-screen buffer
                // feeding on-screen segments) lands at the consumer's origin.
                region.x = node.region.x;
                region.y = node.region.y;
            }
            routed.input.destination_viewport = region;
            routed.input.pixel_viewport = in_window(node, region);
            check_fits(node, region, frame.where);
            routed.range = producer->second.node->range;
            inputs.push_back(std::move(routed));
        }
        if (inputs.empty()) return;
        PlanTask task = make_task(node, TaskKind::assemble, eye, clipped_region(node));
        // The channel's own pixels keep their place among the slabs it blends.
        task.input_frames =
            held_.assemble(node.channel->index, eye, std::move(inputs), request_.data, viewer_);
        emit(node, std::move(task));
    }

    FramePlan finish() {
        FramePlan plan;
        plan.frame = request_.frame;
        plan.interactive = request_.interactive;
        // A destination with no task shows nothing: one that asks for none
        // (its compounds joined their barriers) or is for another mode of
        // its view is left out; any other is a config that renders nothing
        // there, said rather than shown black.
        std::vector<bool> tasked(destinations_.size(), false);
        for (const auto& [channel, tasks] : channel_tasks_) {
            for (const PlanTask& task : tasks) tasked[std::size_t(task.destination)] = true;
        }
        std::vector<int> index(destinations_.size(), -1);
        for (std::size_t d = 0; d < destinations_.size(); ++d) {
            const DestinationInfo& info = destinations_[d];
            if (!tasked[d]) {
                if (info.other_mode || asks_no_task(*info.compound)) continue;
                throw ConfigError(info.compound->where,
                                  "destination channel " + info.resolved.channel->channel +
                                      " plans no task in frame " + std::to_string(request_.frame) +
                                      ": none of its compounds clears, draws or assembles there "
                                      "for the eyes it shows");
            }
            index[d] = int(plan.destinations.size());
            plan.destinations.push_back({info.resolved.channel->channel, info.size,
                                         info.resolved.pixel_viewport, info.resolved.eyes,
                                         info.anaglyph});
        }
        for (auto& [channel, tasks] : channel_tasks_) {
            for (PlanTask& task : tasks) task.destination = index[std::size_t(task.destination)];
        }
        for (const ChannelEntry& entry : channels_.entries()) {
            auto tasks = channel_tasks_.find(entry.index);
            if (tasks == channel_tasks_.end()) continue;
            ChannelPlan channel;
            channel.channel = entry.channel;
            channel.node = entry.node;
            channel.pipe = entry.pipe;
            channel.window = entry.window;
            channel.window_size = entry.window_size;
            channel.tasks = std::move(tasks->second);
            channel.planes_color = planes_of(entry, channel.tasks);
            plan.channels.push_back(std::move(channel));
        }
        plan.swap_barriers = std::move(barriers_);
        return plan;
    }

    // A window keeps what it reads back and what it blends at the precision
    // it goes in: its own slab's pixels join the blend from its planes.
    static ColorFormat planes_of(const ChannelEntry& entry, const std::vector<PlanTask>& tasks) {
        ColorFormat planes = entry.planes_color;
        for (const PlanTask& task : tasks) {
            if (task.kind == TaskKind::readback) planes = wider(planes, task.color_format);
            for (const FrameInput& in : task.input_frames) {
                if (in.op == CompositeOp::alpha) planes = wider(planes, in.color_format);
            }
        }
        return planes;
    }

    const Config& config_;
    const PlanRequest& request_;
    ChannelIndex channels_;
    Matrix4 camera_;
    Vec3 viewer_;
    std::vector<Compound> planned_;
    std::set<std::string> owners_;
    std::vector<DestinationInfo> destinations_;
    std::map<int, std::vector<PlanTask>> channel_tasks_;
    HeldSlabs held_;
    std::map<std::string, std::size_t> barrier_index_;
    std::vector<std::vector<std::string>> barriers_;
};

}  // namespace

FramePlan plan_frame(const Config& config, const PlanRequest& request) {
    return Planner(config, request).plan();
}

FramePlan plan_frame(const ConfigFile& file, const PlanRequest& request) {
    if (file.configs.empty()) {
        throw ConfigError({}, "no config to plan: the file has no `config { }` block");
    }
    return plan_frame(file.configs.front(), request);
}

}  // namespace tessera::core
