// Checks shared by the kernels: every input valid and
// covering the region, orders distinct, inputs sorted by order so the
// result never depends on the order they arrived in.
#pragma once

#include <algorithm>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "pixel_rows.hpp"
#include "tessera/composite/image.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/composite/sparse_image.hpp"

namespace tessera::composite::detail {

// Appends rather than writing "[" + ...: GCC 12 warns falsely (-Wrestrict)
// on a literal plus a temporary string once this is inlined.
inline std::string describe(const PixelViewport& v) {
    std::string text = "[";
    text += std::to_string(v.x);
    text += ' ';
    text += std::to_string(v.y);
    text += ' ';
    text += std::to_string(v.w);
    text += ' ';
    text += std::to_string(v.h);
    text += ']';
    return text;
}

inline bool is_destination(const Image* image, const Image& destination) {
    return image == &destination;
}
inline bool is_destination(const SparseImage*, const Image&) { return false; }

// Inputs: CompositeInput or SparseInput.
template <typename Input>
std::vector<Input> sorted_inputs(std::span<const Input> inputs, const Image& destination,
                                 const PixelViewport& region, const char* where) {
    const std::string w = where;
    if (inputs.empty()) throw std::invalid_argument(w + ": no inputs");
    validate(destination, (w + ": destination").c_str());
    if (!covers(destination.viewport, region)) {
        throw std::invalid_argument(w + ": region " + describe(region) +
                                    " is not inside the destination " +
                                    describe(destination.viewport));
    }
    std::vector<Input> sorted(inputs.begin(), inputs.end());
    std::sort(sorted.begin(), sorted.end(),
              [](const Input& a, const Input& b) { return a.order < b.order; });
    for (std::size_t i = 0; i < sorted.size(); ++i) {
        const std::string input = w + ": input of order " + std::to_string(sorted[i].order);
        if (sorted[i].image == nullptr) throw std::invalid_argument(input + " has no image");
        if (is_destination(sorted[i].image, destination)) {
            throw std::invalid_argument(input +
                                        " is the destination; composite into another image");
        }
        if (i > 0 && sorted[i].order == sorted[i - 1].order) {
            throw std::invalid_argument(w + ": two inputs have order " +
                                        std::to_string(sorted[i].order) +
                                        "; orders must be distinct");
        }
        const auto& image = *sorted[i].image;
        validate(image, input.c_str());
        if (!region.empty() && !covers(image.viewport, region)) {
            throw std::invalid_argument(input + ": viewport " + describe(image.viewport) +
                                        " does not cover the region " + describe(region));
        }
        if (!(image.clear == destination.clear)) {
            throw std::invalid_argument(input + ": clear value differs from the destination's");
        }
    }
    return sorted;
}

// Outside the union of the inputs' regions of interest every input holds
// the clear value, and so does the composite.
inline PixelViewport union_roi(const std::vector<CompositeInput>& inputs,
                               const PixelViewport& region) {
    PixelViewport box;
    for (const CompositeInput& input : inputs) {
        box = unite(box, intersect(roi_in_channel(*input.image), region));
    }
    return box;
}

// After compositing `region`, with the non-clear part inside `box`.
inline void update_destination_roi(Image& destination, const PixelViewport& region,
                                   const PixelViewport& box) {
    const PixelViewport local = roi_in_image(box, destination);
    destination.roi = region == destination.viewport ? local : unite(destination.roi, local);
}

}  // namespace tessera::composite::detail
