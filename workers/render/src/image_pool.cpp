#include "tessera/render/image_pool.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace tessera::render {

ImagePool::ImagePool(std::size_t capacity) : spare_(std::make_shared<Spare>()) {
    spare_->capacity = capacity;
}

void ImagePool::Spare::give(composite::Image image) {
    // Borrowed memory goes back to its lender now, not when the image is
    // next taken: a shared-memory segment held here would stay full.
    composite::drop_borrowed(image);
    // An image whose buffers were all lent has nothing left to reuse, and
    // would only take the place of one that has.
    if (image.color.empty() && image.depth.empty()) return;
    std::lock_guard lock(mutex);
    if (images.size() < capacity) images.push_back(std::move(image));
}

composite::Image ImagePool::take(std::size_t color_bytes, std::size_t depth_values,
                                 const core::PixelViewport& where) {
    std::lock_guard lock(spare_->mutex);
    auto& images = spare_->images;
    auto sized = [&](const composite::Image& i) {
        return i.color.size() == color_bytes && i.depth.size() == depth_values;
    };
    auto found = std::find_if(images.begin(), images.end(),
                              [&](const auto& i) { return sized(i) && i.viewport == where; });
    if (found == images.end()) found = std::find_if(images.begin(), images.end(), sized);
    // Buffers of another size would be allocated again, and their old
    // pixels moved along: new ones cost less.
    if (found == images.end()) return {};
    composite::Image image = std::move(*found);
    images.erase(found);
    return image;
}

composite::Image ImageShape::image(composite::ImageBuffer<std::uint8_t> color_buffer,
                                   composite::ImageBuffer<float> depth_buffer,
                                   const char* where) const {
    if (color_buffer.size() != color_bytes() || depth_buffer.size() != depth_values()) {
        throw std::invalid_argument(
            std::string(where) + ": buffers of " + std::to_string(color_buffer.size()) +
            " color bytes and " + std::to_string(depth_buffer.size()) + " depth values for " +
            std::to_string(color_bytes()) + " and " + std::to_string(depth_values()));
    }
    composite::Image image;
    image.viewport = viewport;
    image.color_format = color_format;
    image.premultiplied = true;
    image.clear = clear;
    image.color = std::move(color_buffer);
    image.depth = std::move(depth_buffer);
    // Nothing is known of the pixels: any of them may differ.
    image.roi = {0, 0, viewport.w, viewport.h};
    return image;
}

bool ImageShape::fits(const composite::Image& image) const {
    return image.viewport == viewport && image.color_format == color_format &&
           image.color.size() == color_bytes() && image.depth.size() == depth_values();
}

composite::Image ImagePool::take(const ImageShape& shape) {
    composite::Image used = take(shape.color_bytes(), shape.depth_values(), shape.viewport);
    // Buffers of an image of this size, format and clear value hold it
    // outside its region of interest, by Image's contract.
    const bool known = used.viewport.w == shape.viewport.w && used.viewport.h == shape.viewport.h &&
                       used.color_format == shape.color_format && used.has_depth() == shape.depth &&
                       used.clear == shape.clear;
    const composite::PixelViewport roi = used.roi;
    // Equal sizes keep the pixels untouched: no allocation and no pass to
    // zero them, which is what the pool is for.
    used.color.resize(shape.color_bytes());
    used.depth.resize(shape.depth_values());
    composite::Image image =
        shape.image(std::move(used.color), std::move(used.depth), "image pool");
    if (known) image.roi = roi;
    return image;
}

std::shared_ptr<const composite::Image> ImagePool::share(composite::Image image) {
    // The deleter holds the spare list weakly: images outliving the pool
    // are freed, not returned.
    std::weak_ptr<Spare> back = spare_;
    return std::shared_ptr<const composite::Image>(
        new composite::Image(std::move(image)), [back](const composite::Image* shared) {
            std::unique_ptr<composite::Image> owned(const_cast<composite::Image*>(shared));
            if (const auto spare = back.lock()) spare->give(std::move(*owned));
        });
}

void ImagePool::give(composite::Image image) { spare_->give(std::move(image)); }

std::size_t ImagePool::size() const {
    std::lock_guard lock(spare_->mutex);
    return spare_->images.size();
}

}  // namespace tessera::render
