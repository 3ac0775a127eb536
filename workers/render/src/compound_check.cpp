#include "tessera/render/compound_check.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace tessera::render {
namespace {

// The first frame of `plan` composited by `op`: its consumer and input.
const core::FrameInput* composited(const core::FramePlan& plan, core::CompositeOp op,
                                   const core::PlanTask** consumer) {
    for (const auto& channel : plan.channels) {
        for (const auto& task : channel.tasks) {
            for (const auto& input : task.input_frames) {
                if (input.op != op) continue;
                *consumer = &task;
                return &input;
            }
        }
    }
    return nullptr;
}

bool whole_range(const core::Range& r) { return r.start <= 0 && r.end >= 1; }

// The first draw of `plan` that renders a range of the data.
const core::PlanTask* range_draw(const core::FramePlan& plan) {
    for (const auto& channel : plan.channels) {
        for (const auto& task : channel.tasks) {
            if (task.kind == core::TaskKind::draw && !whole_range(task.range)) return &task;
        }
    }
    return nullptr;
}

}  // namespace

void check_compounds(const Scene& scene, const core::FramePlan& plan) {
    const core::PlanTask* consumer = nullptr;
    if (const core::FrameInput* input =
            scene.opaque() ? nullptr : composited(plan, core::CompositeOp::depth, &consumer)) {
        throw std::invalid_argument(fmt::format(
            "compound {}: it composites the sort-last (DB) frame '{}' by depth, which keeps the "
            "nearest slab's pixels and drops the rest of a scene with {}; give its output frames "
            "buffer [ COLOR ] to blend the slabs back to front, as volume-DB-alpha.eqc does",
            consumer->compound, input->name,
            scene.volumes.empty() ? "translucent meshes" : "volumes"));
    }
    // An opaque scene's frames are cleared to its background, which no
    // back-to-front blend may start from: its slabs meet by depth.
    if (const core::FrameInput* input =
            scene.opaque() ? composited(plan, core::CompositeOp::alpha, &consumer) : nullptr) {
        throw std::invalid_argument(fmt::format(
            "compound {}: it blends the sort-last (DB) frame '{}' back to front, and the scene "
            "is opaque: its slabs are composited by depth; give its output frames buffer "
            "[ COLOR DEPTH ], as DB-2-ds.eqc does",
            consumer->compound, input->name));
    }
    const bool translucent_meshes = scene.effects.has(Effect::transparency) &&
                                    std::any_of(scene.meshes.begin(), scene.meshes.end(),
                                                [](const Mesh& m) { return m.opacity < 1; });
    const core::PlanTask* range = range_draw(plan);
    if (translucent_meshes && range) {
        // A range of a mesh is a run of its triangles, which lie anywhere in
        // depth among the other ranges' triangles; slabs of a volume do not.
        throw std::invalid_argument(fmt::format(
            "compound {}: it draws the range [{} {}] of a scene with translucent meshes, whose "
            "ranges interleave in depth: no back-to-front order of them blends as the whole "
            "scene does; draw translucent meshes with a compound whose channels draw the whole "
            "range (1-window, 2D, or one per eye)",
            range->compound, range->range.start, range->range.end));
    }
    // VTK resolves multisampled pixels through 8-bit color of its own,
    // which would round every slab that float planes are there to keep.
    if (scene.effects.has(Effect::anti_aliasing) && scene.effect.anti_aliasing.samples > 0) {
        for (const auto& channel : plan.channels) {
            if (channel.planes_color == core::ColorFormat::rgba8) continue;
            throw std::invalid_argument(fmt::format(
                "channel {}: its window draws into {} color planes, which the scene's "
                "multisampled \"anti_aliasing\" ({} samples) would resolve through 8 bits; use "
                "\"fxaa\", which filters the composited frame",
                channel.channel, core::to_string(channel.planes_color),
                scene.effect.anti_aliasing.samples));
        }
    }
    // Every compound makes the frame whole before ambient occlusion reads
    // it, if the frames bring their depth along.
    if (!scene.effects.has(Effect::ambient_occlusion)) return;
    for (const auto& channel : plan.channels) {
        for (const auto& task : channel.tasks) {
            if (task.kind == core::TaskKind::readback && !task.buffers.has(core::Buffer::depth)) {
                throw std::invalid_argument(fmt::format(
                    "compound {}: its output frame '{}' carries no depth, which the scene's "
                    "\"ambient_occlusion\" needs to darken the composited frame; plan the "
                    "scene's frames with plan_for (PlanRequest::destination_depth)",
                    task.compound, task.output_frame));
            }
        }
    }
}

void plan_for(const Scene& scene, core::PlanRequest& request) {
    request.destination_depth = scene.effects.has(Effect::ambient_occlusion);
}

}  // namespace tessera::render
