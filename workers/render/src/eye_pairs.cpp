#include "eye_pairs.hpp"

#include <chrono>
#include <stdexcept>
#include <string>
#include <utility>

#include "tessera/composite/anaglyph.hpp"
#include "tessera/core/frame_plan_json.hpp"

namespace tessera::render {

std::optional<DestinationImage> EyePairs::add(DestinationImage image, const core::Anaglyph& masks) {
    const auto found = waiting_.find(image.destination);
    if (found == waiting_.end()) {
        waiting_.emplace(image.destination, std::move(image));
        return std::nullopt;
    }
    DestinationImage first = std::move(found->second);
    waiting_.erase(found);
    if (first.eye == image.eye || first.eye == core::Eye::cyclop ||
        image.eye == core::Eye::cyclop) {
        throw std::runtime_error("anaglyph destination " + std::to_string(image.destination) +
                                 ": eyes " + core::eye_name(first.eye) + " and " +
                                 core::eye_name(image.eye) + ", expected left and right");
    }
    DestinationImage& left = first.eye == core::Eye::left ? first : image;
    DestinationImage& right = first.eye == core::Eye::left ? image : first;
    const auto start = std::chrono::steady_clock::now();
    composite::anaglyph(left.image, right.image, masks);
    right.seconds +=
        left.seconds +
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    right.eye = core::Eye::cyclop;
    right.ambient_occlusion = right.ambient_occlusion || left.ambient_occlusion;
    right.fxaa = right.fxaa || left.fxaa;
    return std::move(right);
}

void EyePairs::check_done(const core::FramePlan& plan) const {
    if (waiting_.empty()) return;
    const auto& [destination, image] = *waiting_.begin();
    throw std::runtime_error("anaglyph destination " +
                             plan.destinations[std::size_t(destination)].channel + " showed its " +
                             core::eye_name(image.eye) + " eye only: an anaglyph needs both");
}

}  // namespace tessera::render
