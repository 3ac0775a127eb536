#include "held_slabs.hpp"

#include <algorithm>
#include <optional>

namespace tessera::core {
namespace {

Range hull(const Range& a, const Range& b) {
    return {std::min(a.start, b.start), std::max(a.end, b.end)};
}

}  // namespace

void HeldSlabs::cleared(int channel, Eye eye) { held_.erase({channel, eye}); }

void HeldSlabs::drew(int channel, Eye eye, const Range& range) { held_[{channel, eye}] = range; }

std::vector<FrameInput> HeldSlabs::assemble(int channel, Eye eye, std::vector<RoutedInput> inputs,
                                            const DataLayout& data, const Vec3& viewer) {
    const auto held = held_.find({channel, eye});
    std::optional<Range> slab;
    if (held != held_.end()) slab = held->second;
    std::optional<Range> blended;
    for (const RoutedInput& in : inputs) {
        if (in.input.op == CompositeOp::alpha)
            blended = blended ? hull(*blended, in.range) : in.range;
    }
    auto ordered = order_inputs(std::move(inputs), data, viewer, slab);
    if (blended) held_[{channel, eye}] = slab ? hull(*slab, *blended) : *blended;
    return ordered;
}

}  // namespace tessera::core
