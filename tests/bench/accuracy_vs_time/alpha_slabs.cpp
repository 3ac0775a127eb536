#include "alpha_slabs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <utility>

#include "../../unit/composite/codec_frames.hpp"
#include "cpu_time.hpp"
#include "tessera/composite/alpha_composite.hpp"
#include "tessera/composite/roi.hpp"

namespace tessera::bench {
namespace {

using composite::Accumulation;
using composite::ColorFormat;
using composite::CompositeInput;
using composite::Image;

constexpr int slab_counts[] = {2, 4, 8, 16, 32, 64};

// A slab of a translucent volume: every pixel covered, alpha up to 48 of
// 255 (the opacity a slab of a 64-slab split of a dense volume has), color
// premultiplied (each channel at most alpha).
Image slab(std::uint32_t width, std::uint32_t height, std::mt19937& random) {
    Image image = composite::make_image({0, 0, int(width), int(height)}, ColorFormat::rgba8, false);
    std::uniform_int_distribution<int> alpha(0, 48);
    for (std::size_t i = 0; i < image.color.size(); i += 4) {
        const int a = alpha(random);
        std::uniform_int_distribution<int> channel(0, a);
        for (std::size_t c = 0; c < 3; ++c) image.color[i + c] = std::uint8_t(channel(random));
        image.color[i + 3] = std::uint8_t(a);
    }
    composite::update_roi(image);
    return image;
}

// The exact composite of the slabs, back (index 0) to front, rounded once.
std::vector<std::uint8_t> exact(const std::vector<Image>& slabs) {
    const std::size_t size = slabs.front().color.size();
    std::vector<std::uint8_t> out(size);
    for (std::size_t p = 0; p < size; p += 4) {
        double sum[4] = {0, 0, 0, 0};
        for (const Image& s : slabs) {
            const double keep = 1 - s.color[p + 3] / 255.0;
            for (std::size_t c = 0; c < 4; ++c) sum[c] = s.color[p + c] / 255.0 + keep * sum[c];
        }
        for (std::size_t c = 0; c < 4; ++c) {
            out[p + c] = std::uint8_t(std::lround(std::clamp(sum[c], 0.0, 1.0) * 255));
        }
    }
    return out;
}

Image blank(const Image& like, ColorFormat format) {
    return composite::make_image(like.viewport, format, false);
}

Image one_pass(const std::vector<Image>& slabs, Accumulation accumulation) {
    std::vector<CompositeInput> inputs;
    for (std::size_t i = 0; i < slabs.size(); ++i) inputs.push_back({&slabs[i], int(i)});
    Image out = blank(slabs.front(), ColorFormat::rgba8);
    composite::composite_alpha(inputs, out, accumulation);
    return out;
}

// Neighbours in pairs, round after round, each partial image held in
// `carried` until the last round writes rgba8.
Image tree(const std::vector<Image>& slabs, ColorFormat carried) {
    std::vector<const Image*> level;
    for (const Image& s : slabs) level.push_back(&s);
    std::vector<Image> held;  // the partial images of the round before
    while (level.size() > 1) {
        std::vector<Image> next;
        const bool last = level.size() == 2;
        for (std::size_t i = 0; i + 1 < level.size(); i += 2) {
            const CompositeInput pair[] = {{level[i], 0}, {level[i + 1], 1}};
            Image out = blank(*level[i], last ? ColorFormat::rgba8 : carried);
            composite::composite_alpha(pair, out, Accumulation::float32);
            next.push_back(std::move(out));
        }
        held = std::move(next);
        level.clear();
        for (const Image& s : held) level.push_back(&s);
    }
    return std::move(held.front());
}

}  // namespace

std::vector<AlphaSlabsRow> measure_alpha_slabs(std::uint32_t width, std::uint32_t height,
                                               int repeats) {
    std::vector<AlphaSlabsRow> rows;
    std::mt19937 random(7);
    std::vector<Image> slabs;
    for (const int n : slab_counts) {
        while (slabs.size() < std::size_t(n)) slabs.push_back(slab(width, height, random));
        const std::vector<Image> these(slabs.begin(), slabs.begin() + n);
        const auto reference = exact(these);
        auto row = [&](const char* schedule, const char* accumulation, const char* carried,
                       const std::function<Image()>& run) {
            Image result = run();
            const double ms = best_ms(repeats, [&] { result = run(); });
            rows.push_back({n, schedule, accumulation, carried, ms,
                            composite::frames::max_abs_error(reference, result.color),
                            composite::frames::psnr_rgb(reference, result.color)});
            std::fprintf(stderr, "%2d slabs %-13s %-7s %-7s %8.2f ms max error %3d\n", n, schedule,
                         accumulation, carried, ms, rows.back().max_error);
        };
        row("one pass", "rgba8", "-", [&] { return one_pass(these, Accumulation::rgba8); });
        row("one pass", "float32", "-", [&] { return one_pass(these, Accumulation::float32); });
        for (const auto& [name, format] :
             {std::pair{"rgba8", ColorFormat::rgba8}, std::pair{"rgba16f", ColorFormat::rgba16f},
              std::pair{"rgba32f", ColorFormat::rgba32f}}) {
            row("tree of pairs", "float32", name,
                [&, format = format] { return tree(these, format); });
        }
    }
    return rows;
}

nlohmann::json to_json(const AlphaSlabsRow& r) {
    nlohmann::json j = {{"slabs", r.slabs},
                        {"schedule", r.schedule},
                        {"accumulation", r.accumulation},
                        {"carried_as", r.carried_as},
                        {"composite_ms", r.composite_ms},
                        {"max_error", r.max_error}};
    j["psnr_db"] = std::isfinite(r.psnr_db) ? nlohmann::json(r.psnr_db) : nlohmann::json(nullptr);
    return j;
}

std::string markdown(const std::vector<AlphaSlabsRow>& rows, std::uint32_t width,
                     std::uint32_t height) {
    std::string md = "## Alpha precision over the slabs of a DB compound, " +
                     std::to_string(width) + "x" + std::to_string(height) + "\n\n";
    md +=
        "N translucent rgba8 slabs (alpha up to 48 of 255, every pixel covered, fixed seed) "
        "composited back to front, against the exact composite of the same inputs in double "
        "precision rounded once. *One pass*: every slab to the channel that composites it (direct "
        "send). *Tree of pairs*: partial images composited in pairs round after round and carried "
        "between rounds in the given color format (binary swap, radix-k, nested DB compounds); "
        "the last round writes rgba8. Composite time is single-thread CPU, best of the runs.\n\n";
    md +=
        "| slabs | schedule | accumulation | carried as | composite (ms) | max error (levels) | "
        "PSNR RGB (dB) |\n|--:|---|---|---|--:|--:|--:|\n";
    for (const auto& r : rows) {
        char psnr[32] = "exact";
        if (std::isfinite(r.psnr_db)) std::snprintf(psnr, sizeof psnr, "%.2f", r.psnr_db);
        char line[256];
        std::snprintf(line, sizeof line, "| %d | %s | %s | %s | %.2f | %d | %s |\n", r.slabs,
                      r.schedule.c_str(), r.accumulation.c_str(), r.carried_as.c_str(),
                      r.composite_ms, r.max_error, psnr);
        md += line;
    }
    // Where rounding per round breaks a level, and what half floats keep:
    // the reason the planner carries blended frames as rgba16f.
    int eight_breaks = 0, eight_worst = 0, half_worst = 0, most = 0;
    for (const auto& r : rows) {
        if (r.schedule != "tree of pairs") continue;
        most = std::max(most, r.slabs);
        if (r.carried_as == "rgba8") {
            if (r.max_error > 1 && eight_breaks == 0) eight_breaks = r.slabs;
            eight_worst = std::max(eight_worst, r.max_error);
        } else if (r.carried_as == "rgba16f") {
            half_worst = std::max(half_worst, r.max_error);
        }
    }
    if (eight_breaks > 0) {
        md +=
            "\nWhere 8 bits break: carried as rgba8, the tree of pairs is first more than a "
            "level off at " +
            std::to_string(eight_breaks) + " slabs (" + std::to_string(eight_worst) +
            " levels at most up to " + std::to_string(most) +
            "); carried as rgba16f it is at most " + std::to_string(half_worst) +
            (half_worst == 1 ? " level" : " levels") + " off up to " + std::to_string(most) +
            " slabs. So the planner reads back and carries every frame that blends as "
            "rgba16f ([compositing](compositing.md#color-formats)).\n";
    }
    return md;
}

}  // namespace tessera::bench
