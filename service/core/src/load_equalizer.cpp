#include "tessera/core/load_equalizer.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>

#include "number_text.hpp"
#include "tessera/core/initial_splits.hpp"
#include "tessera/core/tiling.hpp"

namespace tessera::core {

namespace {

using Mode = Equalizer::Mode;

// Shares and splits are fractions that the planner snaps to a 1e-8 grid;
// edges that meet within a tenth of that step are one edge.
constexpr double edge_tolerance = 1e-9;

// A zero time still says "almost nothing here": it counts as this fraction of
// the frame's mean, small enough not to bias a balanced split and large
// enough that the density stays positive for the boundary search.
constexpr double zero_time_share = 1e-3;

// How much farther than the cost model the secant may move a boundary. The
// model misjudges a share's cost by the ratio of its densest to its average
// part; on the corner scene of the tests a factor of 3 lets the secant reach
// the balance in a few frames, while a secant made wild by noisy times stays
// within a few model steps, themselves the size of the noise.
constexpr double secant_reach = 3;

using detail::number_text;

std::string number_text(const Range& r) {
    return "[" + number_text(r.start) + " " + number_text(r.end) + "]";
}

bool is_db(Mode mode) { return mode == Mode::db; }

// A box in the split's units: pixels of the destination for 2D, HORIZONTAL
// and VERTICAL; for DB the range along x, spanning [0 1] in y.
struct Box {
    double x0 = 0, y0 = 0, x1 = 1, y1 = 1;
    double lo(bool along_x) const { return along_x ? x0 : y0; }
    double hi(bool along_x) const { return along_x ? x1 : y1; }
    double& lo(bool along_x) { return along_x ? x0 : y0; }
    double& hi(bool along_x) { return along_x ? x1 : y1; }
    friend bool operator==(const Box&, const Box&) = default;
};

double overlap(double a0, double a1, double b0, double b1) {
    return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}

// One child's share in the split's units and its time.
struct Share {
    Box box;
    double time = 0;
};

// The cost model: each child's share with its time spread evenly over it.
struct Cell {
    Box box;
    double density = 0;
};

// The position s along the axis where the model's cost of `box` below s is
// `fraction` of the box's cost. That cost is piecewise linear in s, with kinks
// at the cells' edges, so the answer is exact for the model.
double cost_boundary(const std::vector<Cell>& cells, const Box& box, bool along_x,
                     double fraction) {
    const double lo = box.lo(along_x);
    const double hi = box.hi(along_x);
    struct Ramp {
        double start, end, slope;
    };
    std::vector<Ramp> ramps;
    std::vector<double> kinks{lo, hi};
    for (const Cell& cell : cells) {
        const double across = overlap(cell.box.lo(!along_x), cell.box.hi(!along_x),
                                      box.lo(!along_x), box.hi(!along_x));
        const double start = std::max(cell.box.lo(along_x), lo);
        const double end = std::min(cell.box.hi(along_x), hi);
        if (across <= 0 || end <= start) continue;
        ramps.push_back({start, end, cell.density * across});
        kinks.push_back(start);
        kinks.push_back(end);
    }
    std::sort(kinks.begin(), kinks.end());
    kinks.erase(std::unique(kinks.begin(), kinks.end()), kinks.end());
    const auto cost_below = [&](double s) {
        double cost = 0;
        for (const Ramp& r : ramps) cost += r.slope * std::clamp(s - r.start, 0.0, r.end - r.start);
        return cost;
    };
    const double total = cost_below(hi);
    if (!(total > 0)) return lo + (hi - lo) * fraction;
    const double wanted = total * fraction;
    double below = 0;
    for (std::size_t k = 0; k + 1 < kinks.size(); ++k) {
        const double next = cost_below(kinks[k + 1]);
        if (next >= wanted && next > below) {
            const double t = (wanted - below) / (next - below);
            return kinks[k] + (kinks[k + 1] - kinks[k]) * std::clamp(t, 0.0, 1.0);
        }
        below = next;
    }
    return hi;
}

// Why a frame's samples cannot be used, or nothing when they can.
std::optional<std::string> unusable(std::span<const LoadSample> samples, std::size_t children,
                                    Mode mode) {
    if (samples.size() != children) {
        return std::to_string(samples.size()) + " samples for " + std::to_string(children) +
               " children";
    }
    double total = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const double time = samples[i].time;
        if (!std::isfinite(time) || time < 0) {
            return "child " + std::to_string(i) + ": time " + number_text(time) +
                   "; expected a finite time >= 0";
        }
        total += time;
    }
    if (!std::isfinite(total)) return std::string("the times sum to more than a double holds");
    if (!(total > 0)) return std::string("every time is zero");
    if (is_db(mode)) {
        std::vector<Range> ranges;
        for (std::size_t i = 0; i < samples.size(); ++i) {
            const Range& r = samples[i].range;
            if (!(std::isfinite(r.start) && std::isfinite(r.end) && r.start >= -edge_tolerance &&
                  r.end <= 1 + edge_tolerance && r.end > r.start)) {
                return "child " + std::to_string(i) + ": range " + number_text(r) +
                       "; expected a non-empty range in [0 1]";
            }
            ranges.push_back(r);
        }
        std::sort(ranges.begin(), ranges.end(),
                  [](const Range& a, const Range& b) { return a.start < b.start; });
        double edge = 0;
        for (const Range& r : ranges) {
            if (std::abs(r.start - edge) > edge_tolerance) {
                return "ranges drawn leave a gap or overlap at " + number_text(edge);
            }
            edge = r.end;
        }
        if (std::abs(edge - 1) > edge_tolerance) return std::string("ranges drawn end before 1");
        return std::nullopt;
    }
    double area = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const Viewport& v = samples[i].viewport;
        if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.w) &&
              std::isfinite(v.h) && v.w > 0 && v.h > 0 && v.x >= -edge_tolerance &&
              v.y >= -edge_tolerance && v.x + v.w <= 1 + edge_tolerance &&
              v.y + v.h <= 1 + edge_tolerance)) {
            return "child " + std::to_string(i) + ": viewport " + number_text(v) +
                   "; expected a non-empty viewport in [0 1]";
        }
        area += v.w * v.h;
        for (std::size_t j = 0; j < i; ++j) {
            const Viewport& u = samples[j].viewport;
            if (overlap(v.x, v.x + v.w, u.x, u.x + u.w) * overlap(v.y, v.y + v.h, u.y, u.y + u.h) >
                edge_tolerance) {
                return "viewports drawn by children " + std::to_string(j) + " and " +
                       std::to_string(i) + " overlap";
            }
        }
    }
    if (std::abs(area - 1) > edge_tolerance * static_cast<double>(samples.size())) {
        return "viewports drawn cover " + number_text(area) + " of the compound; expected 1";
    }
    return std::nullopt;
}

// The children's tiles as a binary tree, the layout initial_split gives: each
// node halves its children (the first count / 2 take the low side) and its
// box; 2D alternates x and y from x, VERTICAL and DB always split x,
// HORIZONTAL always y, which makes stripes in child order.
struct SplitLayout {
    Mode mode;
    double width, height;                  // the compound in the split's units
    double minimum_width, minimum_height;  // the smallest tile
    bool pixels;                           // boundaries land on whole units

    bool first_along_x() const { return mode != Mode::horizontal; }
    bool next_along_x(bool along_x) const { return mode == Mode::two_d ? !along_x : along_x; }

    // The least extent along `measure_x` that `count` children need.
    double extent(std::size_t count, bool along_x, bool measure_x) const {
        if (count == 1) return measure_x ? minimum_width : minimum_height;
        const std::size_t left = count / 2;
        const double a = extent(left, next_along_x(along_x), measure_x);
        const double b = extent(count - left, next_along_x(along_x), measure_x);
        return along_x == measure_x ? a + b : std::max(a, b);
    }

    Box unit(const Viewport& v) const {
        return {v.x * width, v.y * height, (v.x + v.w) * width, (v.y + v.h) * height};
    }
    Box unit(const Range& r) const { return {r.start, 0, r.end, 1}; }
    std::vector<Share> shares(std::span<const LoadSample> samples) const {
        std::vector<Share> out;
        for (const LoadSample& s : samples) {
            out.push_back({is_db(mode) ? unit(s.range) : unit(s.viewport), s.time});
        }
        return out;
    }
};

// Where a measured frame put a node's boundary and which fraction of the
// node's time fell below it.
struct NodeMeasure {
    double boundary = 0;
    double fraction = 0;
};

std::optional<NodeMeasure> measure_node(const std::vector<Share>& shares, std::size_t first,
                                        std::size_t left, std::size_t count, bool along_x) {
    double boundary = shares[first + left].box.lo(along_x);
    double below = 0;
    double total = 0;
    for (std::size_t i = first; i < first + count; ++i) {
        if (i >= first + left) boundary = std::min(boundary, shares[i].box.lo(along_x));
        (i < first + left ? below : total) += shares[i].time;
    }
    total += below;
    if (!(total > 0)) return std::nullopt;
    return NodeMeasure{boundary, below / total};
}

// How far a boundary moves toward the prediction. Equalizer blends with the
// old split by `damping` below 1 and switches damping off at 1 (its stress
// configs write `damping 1` for an undamped equalizer); the corpus is
// written for that rule, so Tessera reads it the same way.
double damping_gain(double damping) { return damping >= 1 ? 1 : 1 - damping; }

struct Tiler {
    const SplitLayout& layout;
    const std::vector<Box>& old;         // the current tiles
    const std::vector<Cell>* cells;      // null: keep the old boundaries
    const std::vector<Share>* measured;  // the frame the cells come from
    const std::vector<Share>* previous;  // the frame before it, when usable
    double gain;  // 1 - damping: how far a boundary goes toward the prediction
    std::vector<Box>& out;
    const std::vector<double>* usage = nullptr;  // per child; null: every child whole

    // The share of the node's time its low side is to take: its children's
    // part of the node's usage.
    double wanted_fraction(std::size_t first, std::size_t left, std::size_t count) const {
        if (!usage) return static_cast<double>(left) / static_cast<double>(count);
        double below = 0;
        double all = 0;
        for (std::size_t i = first; i < first + count; ++i) {
            (i < first + left ? below : all) += (*usage)[i];
        }
        return below / (below + all);
    }

    // The boundary that balances the node: where the secant through the last
    // two frames' measurements of this node reaches the wanted fraction, when
    // they differ in boundary and agree that more room below means more time
    // below; where the cost model puts it otherwise. The secant finds the
    // balance of a cost the model's evenly spread shares misjudge (a peak at
    // one edge of a share) in a few frames; bracketed, it stays between the
    // two measurements.
    double target(const Box& box, std::size_t first, std::size_t left, std::size_t count,
                  bool along_x) const {
        const double wanted = wanted_fraction(first, left, count);
        const double model = cost_boundary(*cells, box, along_x, wanted);
        if (!previous) return model;
        const auto now = measure_node(*measured, first, left, count, along_x);
        const auto before = measure_node(*previous, first, left, count, along_x);
        const double resolution = layout.pixels ? 1 : minimum_range;
        if (!now || !before || std::abs(now->boundary - before->boundary) < resolution) {
            return model;
        }
        const double slope =
            (now->fraction - before->fraction) / (now->boundary - before->boundary);
        if (!(slope > 0)) return model;
        double secant = now->boundary + (wanted - now->fraction) / slope;
        if ((now->fraction - wanted) * (before->fraction - wanted) < 0) {
            secant = std::clamp(secant, std::min(now->boundary, before->boundary),
                                std::max(now->boundary, before->boundary));
        }
        // Noise in two close measurements makes a wild slope: the secant may
        // go only so many times as far as the model would.
        const double reach = secant_reach * std::abs(model - now->boundary);
        secant = std::clamp(secant, now->boundary - reach, now->boundary + reach);
        return std::clamp(secant, box.lo(along_x), box.hi(along_x));
    }

    double step(double old_boundary, double wanted) const {
        if (!layout.pixels) return old_boundary + gain * (wanted - old_boundary);
        // A pixel boundary moves only when the prediction is a pixel or more
        // away: closer than that, rounding alone would make a converged split
        // flicker between neighbouring pixels. When it moves, it moves at
        // least one pixel.
        const double delta = wanted - old_boundary;
        if (gain == 0 || std::abs(delta) < 1) return old_boundary;
        double moved = std::round(gain * delta);
        if (moved == 0) moved = delta > 0 ? 1 : -1;
        return old_boundary + moved;
    }

    void place(const Box& box, std::size_t first, std::size_t count, bool along_x) {
        if (count == 1) {
            out[first] = box;
            return;
        }
        const std::size_t left = count / 2;
        const bool next = layout.next_along_x(along_x);
        double boundary = old[first + left].lo(along_x);
        for (std::size_t i = first + left; i < first + count; ++i) {
            boundary = std::min(boundary, old[i].lo(along_x));
        }
        if (cells) boundary = step(boundary, target(box, first, left, count, along_x));
        boundary = std::clamp(boundary, box.lo(along_x) + layout.extent(left, next, along_x),
                              box.hi(along_x) - layout.extent(count - left, next, along_x));
        Box a = box;
        Box b = box;
        a.hi(along_x) = boundary;
        b.lo(along_x) = boundary;
        place(a, first, left, next);
        place(b, first + left, count - left, next);
    }
};

SplitLayout layout_of(const LoadEqualizerSettings& s) {
    if (is_db(s.mode)) return {s.mode, 1, 1, minimum_range, 1, false};
    return {s.mode,
            static_cast<double>(s.destination.w),
            static_cast<double>(s.destination.h),
            static_cast<double>(s.minimum_width),
            static_cast<double>(s.minimum_height),
            true};
}

// The current split's tiles, checked to be the layout's.
std::vector<Box> current_tiles(const EqualizerSplit& current, const SplitLayout& layout,
                               std::size_t n) {
    std::vector<Box> tiles(n);
    if (is_db(layout.mode)) {
        if (current.ranges.size() != n || !current.viewports.empty()) {
            throw std::invalid_argument(
                "load equalizer: current split has " + std::to_string(current.ranges.size()) +
                " ranges and " + std::to_string(current.viewports.size()) +
                " viewports; expected " + std::to_string(n) + " ranges, one per child");
        }
        double edge = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const Range& r = current.ranges[i];
            if (!(std::isfinite(r.start) && std::isfinite(r.end) && r.end > r.start) ||
                std::abs(r.start - edge) > edge_tolerance) {
                throw std::invalid_argument("load equalizer: current range " + std::to_string(i) +
                                            " is " + number_text(r) + "; expected it to start at " +
                                            number_text(edge) + " and not be empty");
            }
            edge = r.end;
            tiles[i] = {i == 0 ? 0 : tiles[i - 1].x1, 0, i + 1 == n ? 1 : r.end, 1};
        }
        if (std::abs(edge - 1) > edge_tolerance) {
            throw std::invalid_argument("load equalizer: current ranges end at " +
                                        number_text(edge) + "; expected 1");
        }
        return tiles;
    }
    if (current.viewports.size() != n || !current.ranges.empty()) {
        throw std::invalid_argument("load equalizer: current split has " +
                                    std::to_string(current.viewports.size()) + " viewports and " +
                                    std::to_string(current.ranges.size()) + " ranges; expected " +
                                    std::to_string(n) + " viewports, one per child");
    }
    const PixelViewport parent{0, 0, static_cast<int>(layout.width),
                               static_cast<int>(layout.height)};
    for (std::size_t i = 0; i < n; ++i) {
        PixelViewport tile;
        try {
            tile = apply_viewport(parent, current.viewports[i]);
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument("load equalizer: current viewport " + std::to_string(i) +
                                        ": " + e.what());
        }
        tiles[i] = {static_cast<double>(tile.x), static_cast<double>(tile.y),
                    static_cast<double>(tile.x + tile.w), static_cast<double>(tile.y + tile.h)};
    }
    std::vector<Box> relaid(n);
    Tiler{layout, tiles, nullptr, nullptr, nullptr, 0, relaid}.place(
        Box{0, 0, layout.width, layout.height}, 0, n, layout.first_along_x());
    for (std::size_t i = 0; i < n; ++i) {
        if (relaid[i] != tiles[i]) {
            throw std::invalid_argument(
                "load equalizer: current viewport " + std::to_string(i) + " " +
                number_text(current.viewports[i]) + " is not where the layout of " +
                std::to_string(n) + " children puts it; expected the tiling initial_split gives");
        }
    }
    return tiles;
}

void check_settings(const LoadEqualizerSettings& s, std::size_t children) {
    if (!(s.damping >= 0 && s.damping <= 1)) {
        throw std::invalid_argument("load equalizer: damping " + number_text(s.damping) +
                                    "; expected a value in [0 1]");
    }
    if (!s.usage.empty() && s.usage.size() != children) {
        throw std::invalid_argument("load equalizer: " + std::to_string(s.usage.size()) +
                                    " usages for " + std::to_string(children) + " children");
    }
    for (const double u : s.usage) {
        if (!(u > 0 && u <= 1)) {
            throw std::invalid_argument("load equalizer: usage " + number_text(u) +
                                        "; expected a value in (0 1]");
        }
    }
    if (is_db(s.mode)) {
        if (static_cast<double>(children) * minimum_range > 1) {
            throw std::invalid_argument("load equalizer: " + std::to_string(children) +
                                        " children do not fit [0 1] in ranges of at least " +
                                        number_text(minimum_range));
        }
        return;
    }
    if (s.minimum_width < 1 || s.minimum_height < 1) {
        throw std::invalid_argument("load equalizer: minimum tile " +
                                    std::to_string(s.minimum_width) + "x" +
                                    std::to_string(s.minimum_height) + "; expected at least 1x1");
    }
    const SplitLayout layout = layout_of(s);
    const double need_w = layout.extent(children, layout.first_along_x(), true);
    const double need_h = layout.extent(children, layout.first_along_x(), false);
    if (s.destination.w < need_w || s.destination.h < need_h) {
        throw std::invalid_argument("load equalizer: destination of " +
                                    std::to_string(s.destination.w) + "x" +
                                    std::to_string(s.destination.h) + " pixels is too small for " +
                                    std::to_string(children) + " children; expected at least " +
                                    std::to_string(static_cast<int>(need_w)) + "x" +
                                    std::to_string(static_cast<int>(need_h)));
    }
}

std::vector<Cell> cost_model(const std::vector<Share>& shares) {
    double mean = 0;
    for (const Share& s : shares) mean += s.time;
    mean /= static_cast<double>(shares.size());
    std::vector<Cell> cells;
    for (const Share& s : shares) {
        const double area = (s.box.x1 - s.box.x0) * (s.box.y1 - s.box.y0);
        cells.push_back({s.box, std::max(s.time, zero_time_share * mean) / area});
    }
    return cells;
}

}  // namespace

LoadEqualizerResult equalize_load(const EqualizerSplit& current,
                                  std::span<const LoadSample> samples,
                                  const LoadEqualizerSettings& settings,
                                  std::span<const LoadSample> previous) {
    const std::size_t n = is_db(settings.mode) ? current.ranges.size() : current.viewports.size();
    LoadEqualizerResult result;
    if (current.ranges.empty() && current.viewports.empty()) return result;
    check_settings(settings, n);
    const SplitLayout layout = layout_of(settings);
    const std::vector<Box> old = current_tiles(current, layout, n);
    std::vector<Share> measured;
    std::vector<Share> before;
    std::vector<Cell> cells;
    if (auto why = unusable(samples, n, settings.mode)) {
        result.ignored = std::move(*why);
    } else {
        measured = layout.shares(samples);
        cells = cost_model(measured);
        if (!previous.empty() && !unusable(previous, n, settings.mode)) {
            before = layout.shares(previous);
        }
    }
    std::vector<Box> next(n);
    Tiler{layout,
          old,
          cells.empty() ? nullptr : &cells,
          &measured,
          before.empty() ? nullptr : &before,
          damping_gain(settings.damping),
          next,
          settings.usage.empty() ? nullptr : &settings.usage}
        .place(Box{0, 0, layout.width, layout.height}, 0, n, layout.first_along_x());
    if (is_db(settings.mode)) {
        for (std::size_t i = 0; i < n; ++i) {
            result.split.ranges.push_back({i == 0 ? 0 : next[i].x0, i + 1 == n ? 1 : next[i].x1});
        }
        return result;
    }
    for (const Box& b : next) {
        result.split.viewports.push_back({b.x0 / layout.width, b.y0 / layout.height,
                                          (b.x1 - b.x0) / layout.width,
                                          (b.y1 - b.y0) / layout.height});
    }
    return result;
}

LoadEqualizerSettings load_equalizer_settings(const Equalizer& equalizer,
                                              const PixelViewport& destination) {
    LoadEqualizerSettings settings;
    settings.mode = equalizer.mode.value_or(Mode::two_d);
    settings.damping = equalizer.damping.value_or(default_damping);
    settings.destination = destination;
    return settings;
}

}  // namespace tessera::core
