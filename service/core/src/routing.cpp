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
                                     const Vec3& eye) {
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
    std::stable_sort(inputs.begin(), inputs.end(), [&](const RoutedInput& a, const RoutedInput& b) {
        const bool a_alpha = a.input.op == CompositeOp::alpha;
        const bool b_alpha = b.input.op == CompositeOp::alpha;
        if (a_alpha != b_alpha) return b_alpha;
        if (!a_alpha) return false;
        return std::make_tuple(-distance(a.range), a.range.start) <
               std::make_tuple(-distance(b.range), b.range.start);
    });
    std::vector<FrameInput> ordered;
    for (auto& routed : inputs) {
        routed.input.order = static_cast<int>(ordered.size());
        ordered.push_back(std::move(routed.input));
    }
    return ordered;
}

}  // namespace tessera::core
