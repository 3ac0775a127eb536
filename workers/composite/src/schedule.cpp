#include "tessera/composite/schedule.hpp"

#include <stdexcept>
#include <string>
#include <vector>

#include "sort_last.hpp"
#include "tessera/composite/binary_swap.hpp"
#include "tessera/composite/direct_send.hpp"

namespace tessera::composite {

const char* to_string(Schedule schedule) {
    switch (schedule) {
        case Schedule::direct_send:
            return "direct_send";
        case Schedule::binary_swap:
            return "binary_swap";
    }
    return "unknown";
}

Image composite_images(std::span<const Image> images, CompositeOp op, int threads) {
    if (images.empty()) throw std::invalid_argument("composite_images: no images");
    detail::check_local(images[0], op, "composite_images");
    std::vector<CompositeInput> inputs;
    inputs.reserve(images.size());
    for (std::size_t i = 0; i < images.size(); ++i) {
        inputs.push_back({&images[i], static_cast<int>(i)});
    }
    const Image& first = images[0];
    Image result = detail::make_destination(first, first.viewport, first.color_format, op);
    detail::composite_into(op, inputs, result, first.viewport, threads);
    return result;
}

void composite_sort_last(Schedule schedule, Communicator& communicator, const Image& local,
                         CompositeOp op, Image& result, int threads) {
    switch (schedule) {
        case Schedule::direct_send:
            return direct_send(communicator, local, op, result, threads);
        case Schedule::binary_swap:
            return binary_swap(communicator, local, op, result, threads);
    }
    throw std::invalid_argument("composite_sort_last: unknown schedule " +
                                std::to_string(static_cast<int>(schedule)));
}

}  // namespace tessera::composite
