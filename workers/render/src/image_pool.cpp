#include "tessera/render/image_pool.hpp"

#include <utility>

namespace tessera::render {

ImagePool::ImagePool(std::size_t capacity) : spare_(std::make_shared<Spare>()) {
    spare_->capacity = capacity;
}

void ImagePool::Spare::give(composite::Image image) {
    // Borrowed memory goes back to its lender now, not when the image is
    // next taken: a shared-memory segment held here would stay full.
    composite::drop_borrowed(image);
    std::lock_guard lock(mutex);
    if (images.size() < capacity) images.push_back(std::move(image));
}

composite::Image ImagePool::take(std::size_t color_bytes, std::size_t depth_values) {
    std::lock_guard lock(spare_->mutex);
    auto& images = spare_->images;
    if (images.empty()) return {};
    std::size_t best = images.size() - 1;
    for (std::size_t i = 0; i < images.size(); ++i) {
        if (images[i].color.size() == color_bytes && images[i].depth.size() == depth_values) {
            best = i;
            break;
        }
    }
    composite::Image image = std::move(images[best]);
    images.erase(images.begin() + static_cast<std::ptrdiff_t>(best));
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
