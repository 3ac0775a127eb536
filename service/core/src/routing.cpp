#include "tessera/core/routing.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace tessera::core {

namespace {

double coordinate(const Vec3& v, Axis axis) {
    switch (axis) {
        case Axis::x:
            return v.x;
        case Axis::y:
            return v.y;
        case Axis::z:
            return v.z;
    }
    return v.z;
}

}  // namespace

CompositeOp composite_op(const Range& produced, const Range& consumed, BufferMask frame_buffers) {
    if (produced == consumed) return CompositeOp::tile;
    return frame_buffers.has(Buffer::depth) ? CompositeOp::depth : CompositeOp::alpha;
}

std::vector<FrameInput> order_inputs(std::vector<RoutedInput> inputs, const DataLayout& data,
                                     const Vec3& eye, std::optional<Range> held) {
    const double low = coordinate(data.min, data.axis);
    const double extent = coordinate(data.max, data.axis) - low;
    const double viewer = coordinate(eye, data.axis);
    // Slabs along one axis never overlap, and a ray from the eye crosses
    // the slabs on one side of it only, from near to far; so drawing by
    // decreasing distance of the slab's centre from the eye is back to
    // front on both sides at once.
    const auto distance = [&](const Range& range) {
        return std::abs(low + (range.start + range.end) / 2 * extent - viewer);
    };
    const bool blends = std::any_of(inputs.begin(), inputs.end(), [](const RoutedInput& in) {
        return in.input.op == CompositeOp::alpha;
    });
    struct Sorted {
        RoutedInput routed;
        bool held = false;  // the channel's own slab: it takes an order and is not an input
    };
    std::vector<Sorted> sorted;
    for (auto& routed : inputs) sorted.push_back({std::move(routed)});
    if (held && blends) {
        Sorted own{{}, true};
        own.routed.input.op = CompositeOp::alpha;
        own.routed.range = *held;
        sorted.push_back(std::move(own));
    }
    std::stable_sort(sorted.begin(), sorted.end(), [&](const Sorted& a, const Sorted& b) {
        const bool a_alpha = a.routed.input.op == CompositeOp::alpha;
        const bool b_alpha = b.routed.input.op == CompositeOp::alpha;
        if (a_alpha != b_alpha) return b_alpha;
        if (!a_alpha) return false;
        return std::make_tuple(-distance(a.routed.range), a.routed.range.start) <
               std::make_tuple(-distance(b.routed.range), b.routed.range.start);
    });
    std::vector<FrameInput> ordered;
    for (std::size_t i = 0; i < sorted.size(); ++i) {
        if (sorted[i].held) continue;
        sorted[i].routed.input.order = static_cast<int>(i);
        ordered.push_back(std::move(sorted[i].routed.input));
    }
    return ordered;
}

}  // namespace tessera::core
