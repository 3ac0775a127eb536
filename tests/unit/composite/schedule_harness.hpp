// Runs a sort-last schedule over in-memory participants and compares it
// with the sequential composite.
#pragma once

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "tessera/composite/communicator.hpp"
#include "tessera/composite/schedule.hpp"
#include "test_images.hpp"

namespace tessera::composite::testing {

using ScheduleFunction = std::function<void(Communicator&, const Image&, CompositeOp, Image&, int)>;

// images[r] is rank r's; returns every rank's result, each starting empty.
inline std::vector<Image> run_schedule_ranks(const ScheduleFunction& schedule,
                                             const std::vector<Image>& images, CompositeOp op,
                                             int threads = 1) {
    std::vector<Image> results(images.size());
    run_participants(static_cast<int>(images.size()), [&](Communicator& communicator) {
        const auto rank = static_cast<std::size_t>(communicator.rank());
        schedule(communicator, images[rank], op, results[rank], threads);
    });
    return results;
}

// Rank 0's result.
inline Image run_schedule(const ScheduleFunction& schedule, const std::vector<Image>& images,
                          CompositeOp op, int threads = 1) {
    return std::move(run_schedule_ranks(schedule, images, op, threads)[0]);
}

// One rendered-looking image per participant; depth on 8 levels so that
// ties are common, a NaN pixel shared by two of them, and every third
// participant blank (an empty region of interest).
inline std::vector<Image> depth_images(int n, PixelViewport viewport) {
    std::vector<Image> images;
    for (int r = 0; r < n; ++r) {
        if (r % 3 == 2) {
            images.push_back(make_image(viewport, ColorFormat::rgba8, true));
            continue;
        }
        images.push_back(blob_image(viewport, ColorFormat::rgba8, true,
                                    static_cast<std::uint32_t>(1000 + r), 8));
    }
    if (n >= 2 && viewport.area() > 0) {
        images[0].depth[0] = std::nanf("");
        images[1].depth[0] = std::nanf("");
        update_roi(images[0]);
        update_roi(images[1]);
    }
    return images;
}

// Premultiplied translucent slabs, the last participant's blank.
inline std::vector<Image> alpha_images(int n, PixelViewport viewport) {
    std::vector<Image> images;
    for (int r = 0; r < n; ++r) {
        if (r == n - 1 && n > 1) {
            images.push_back(make_image(viewport, ColorFormat::rgba8, false));
            continue;
        }
        images.push_back(
            blob_image(viewport, ColorFormat::rgba8, false, static_cast<std::uint32_t>(2000 + r)));
    }
    return images;
}

}  // namespace tessera::composite::testing
