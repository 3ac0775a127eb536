#include "tessera/render/compound_check.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace tessera::render {
namespace {

// The first frame of `plan` composited by depth: its consumer and input.
const core::FrameInput* depth_composited(const core::FramePlan& plan,
                                         const core::PlanTask** consumer) {
    for (const auto& channel : plan.channels) {
        for (const auto& task : channel.tasks) {
            for (const auto& input : task.input_frames) {
                if (input.op != core::CompositeOp::depth) continue;
                *consumer = &task;
                return &input;
            }
        }
    }
    return nullptr;
}

bool whole_range(const core::Range& r) { return r.start <= 0 && r.end >= 1; }

// What of its destination's frame a draw renders.
enum class Part : std::uint8_t { tile, range };

// The first draw of `plan` that renders a part of its destination's frame:
// a tile of its pixels (or a range as well), or a range of the data.
const core::PlanTask* partial_draw(const core::FramePlan& plan, Part part) {
    for (const auto& channel : plan.channels) {
        for (const auto& task : channel.tasks) {
            if (task.kind != core::TaskKind::draw) continue;
            const auto& size = plan.destinations.at(std::size_t(task.destination)).size;
            const auto& v = task.destination_viewport;
            const bool whole_frame =
                v.x <= 0 && v.y <= 0 && v.x + v.w >= size.w && v.y + v.h >= size.h;
            if (!whole_range(task.range) || (part == Part::tile && !whole_frame)) return &task;
        }
    }
    return nullptr;
}

}  // namespace

void check_compounds(const Scene& scene, const core::FramePlan& plan) {
    const core::PlanTask* consumer = nullptr;
    if (const core::FrameInput* input =
            scene.opaque() ? nullptr : depth_composited(plan, &consumer)) {
        throw std::invalid_argument(fmt::format(
            "compound {}: it composites the sort-last (DB) frame '{}' by depth, which keeps the "
            "nearest slab's pixels and drops the rest of a scene with {}; give its output frames "
            "buffer [ COLOR ] to blend the slabs back to front, as volume-DB-alpha.eqc does",
            consumer->compound, input->name,
            scene.volumes.empty() ? "translucent meshes" : "volumes"));
    }
    const bool translucent_meshes = scene.effects.has(Effect::transparency) &&
                                    std::any_of(scene.meshes.begin(), scene.meshes.end(),
                                                [](const Mesh& m) { return m.opacity < 1; });
    const core::PlanTask* range = partial_draw(plan, Part::range);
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
    // FXAA filters the composited frame (Window::finish), which every
    // compound makes whole; every tile and range bakes shadow maps from the
    // whole scene. Ambient occlusion alone reads pixels a part lacks.
    if (!scene.effects.has(Effect::ambient_occlusion)) return;
    const core::PlanTask* part = partial_draw(plan, Part::tile);
    if (!part) return;
    const auto& v = part->destination_viewport;
    const std::string what =
        whole_range(part->range)
            ? fmt::format("the tile [{} {} {} {}] of the frame", v.x, v.y, v.w, v.h)
            : fmt::format("the range [{} {}] of the data", part->range.start, part->range.end);
    throw std::invalid_argument(fmt::format(
        "compound {}: it draws {}, and the scene's effect \"ambient_occlusion\" is not exact on "
        "part of a frame: it darkens each pixel by the depth of the pixels around it, which a "
        "part of the frame does not have; draw it with a compound whose channels render whole "
        "frames (1-window, or one per eye), or without \"ambient_occlusion\"",
        part->compound, what));
}

}  // namespace tessera::render
