#include "tessera/core/load_equalizer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "corner_scene.hpp"
#include "tessera/core/initial_splits.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/tiling.hpp"

namespace tessera::core {
namespace {

using ::testing::HasSubstr;
using Mode = Equalizer::Mode;
using test::imbalance;
using test::Scene;

const PixelViewport destination{0, 0, 1280, 1024};

// ---- the synthetic scene -------------------------------------------------

// What a child draws: its split share snapped to whole pixels, as the planner
// gives it, in fractions of the destination.
Viewport drawn(const Viewport& v) {
    return relative_viewport(destination, apply_viewport(destination, v));
}

std::vector<LoadSample> measure(const Scene& scene, const EqualizerSplit& split, Mode mode) {
    std::vector<LoadSample> samples;
    if (mode == Mode::db) {
        for (const Range& r : split.ranges) samples.push_back({{}, r, scene.time(r)});
    } else {
        for (const Viewport& v : split.viewports) {
            samples.push_back({drawn(v), {}, scene.time(drawn(v))});
        }
    }
    return samples;
}

// The split partitions the compound: DB ranges cover [0 1] in order edge to
// edge; viewports cover every pixel of the destination once, each at least
// one pixel wide and high.
void expect_partition(const EqualizerSplit& split, Mode mode, std::size_t children) {
    if (mode == Mode::db) {
        ASSERT_EQ(split.ranges.size(), children);
        ASSERT_TRUE(split.viewports.empty());
        EXPECT_EQ(split.ranges.front().start, 0);
        EXPECT_EQ(split.ranges.back().end, 1);
        for (std::size_t i = 0; i < children; ++i) {
            const Range& r = split.ranges[i];
            ASSERT_TRUE(std::isfinite(r.start) && std::isfinite(r.end));
            EXPECT_GE(r.end - r.start, minimum_range * (1 - 1e-9)) << "range " << i;
            if (i > 0) {
                EXPECT_EQ(r.start, split.ranges[i - 1].end) << "range " << i;
            }
        }
        return;
    }
    ASSERT_EQ(split.viewports.size(), children);
    ASSERT_TRUE(split.ranges.empty());
    long long area = 0;
    std::vector<PixelViewport> tiles;
    for (const Viewport& v : split.viewports) {
        ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.w) &&
                    std::isfinite(v.h));
        const PixelViewport tile = apply_viewport(destination, v);
        EXPECT_GE(tile.w, 1);
        EXPECT_GE(tile.h, 1);
        for (const PixelViewport& other : tiles) {
            const int w = std::min(tile.x + tile.w, other.x + other.w) - std::max(tile.x, other.x);
            const int h = std::min(tile.y + tile.h, other.y + other.h) - std::max(tile.y, other.y);
            EXPECT_FALSE(w > 0 && h > 0) << "tiles overlap";
        }
        tiles.push_back(tile);
        area += tile.area();
    }
    EXPECT_EQ(area, destination.area());
}

LoadEqualizerSettings settings(Mode mode, double damping = default_damping) {
    LoadEqualizerSettings s;
    s.mode = mode;
    s.damping = damping;
    s.destination = destination;
    return s;
}

const char* mode_name(Mode mode) {
    switch (mode) {
        case Mode::two_d:
            return "2D";
        case Mode::db:
            return "DB";
        case Mode::horizontal:
            return "HORIZONTAL";
        case Mode::vertical:
            return "VERTICAL";
    }
    return "?";
}

// ---- convergence on the unbalanced scene -----------------------------------

struct ConvergenceCase {
    Mode mode;
    std::size_t children;
    bool far_corner;
};

void PrintTo(const ConvergenceCase& c, std::ostream* os) {
    *os << mode_name(c.mode) << ", " << c.children << " children"
        << (c.far_corner ? ", peak at the far corner" : "");
}

std::string case_name(const testing::TestParamInfo<ConvergenceCase>& info) {
    return std::string(mode_name(info.param.mode)) + "_" + std::to_string(info.param.children) +
           (info.param.far_corner ? "_far" : "_near");
}

class CornerScene : public testing::TestWithParam<ConvergenceCase> {};

// The bound: within 10 frames the slowest child takes at most 1.15
// times the fastest, and the split stays that good.
TEST_P(CornerScene, ConvergesWithinTenFramesToImbalanceBelowOnePointOneFive) {
    const auto [mode, n, far] = GetParam();
    Scene scene;
    scene.far_corner = far;
    EqualizerSplit split = initial_split(mode, n);
    const double initial = imbalance(measure(scene, split, mode));
    int converged = -1;
    double at_ten = 0;
    std::vector<LoadSample> previous;
    for (int frame = 0; frame <= 40; ++frame) {
        const auto samples = measure(scene, split, mode);
        const double now = imbalance(samples);
        if (frame == 10) at_ten = now;
        if (now <= 1.15 && converged < 0) converged = frame;
        if (now > 1.15) converged = -1;
        const LoadEqualizerResult next = equalize_load(split, samples, settings(mode), previous);
        ASSERT_EQ(next.ignored, "");
        expect_partition(next.split, mode, n);
        split = next.split;
        previous = samples;
    }
    std::cout << "[ load_equalizer ] " << mode_name(mode) << " " << n << " children, peak at "
              << (far ? "far" : "near") << " end: initial imbalance " << initial
              << ", frames to converge " << converged << ", imbalance at frame 10 " << at_ten
              << ", after 40 frames " << imbalance(measure(scene, split, mode)) << "\n";
    RecordProperty("frames_to_converge", converged);
    RecordProperty("imbalance_at_frame_10", std::to_string(at_ten));
    EXPECT_GE(converged, 0);
    EXPECT_LE(converged, 10);
    EXPECT_LE(at_ten, 1.15);
}

std::vector<ConvergenceCase> convergence_cases() {
    std::vector<ConvergenceCase> cases;
    for (const Mode mode : {Mode::two_d, Mode::db, Mode::vertical, Mode::horizontal}) {
        for (const std::size_t n : {2u, 3u, 4u, 7u}) {
            for (const bool far : {false, true}) cases.push_back({mode, n, far});
        }
    }
    return cases;
}

INSTANTIATE_TEST_SUITE_P(LoadEqualizer, CornerScene, testing::ValuesIn(convergence_cases()),
                         case_name);

// Once converged, a static scene keeps its split: no boundary moves a pixel
// (2D) or 1e-4 of the range (DB) in 50 frames.
TEST(LoadEqualizer, StaticSceneDoesNotOscillate) {
    Scene scene;
    for (const Mode mode : {Mode::two_d, Mode::db, Mode::vertical, Mode::horizontal}) {
        for (const std::size_t n : {2u, 3u, 4u, 7u}) {
            EqualizerSplit split = initial_split(mode, n);
            std::vector<LoadSample> previous;
            const auto step = [&] {
                const auto samples = measure(scene, split, mode);
                const EqualizerSplit next =
                    equalize_load(split, samples, settings(mode), previous).split;
                previous = samples;
                return next;
            };
            for (int frame = 0; frame < 20; ++frame) split = step();
            double largest = 0;
            for (int frame = 0; frame < 50; ++frame) {
                const EqualizerSplit next = step();
                for (std::size_t i = 0; i < n; ++i) {
                    if (mode == Mode::db) {
                        largest =
                            std::max(largest, std::abs(next.ranges[i].end - split.ranges[i].end));
                    } else {
                        const PixelViewport a = apply_viewport(destination, split.viewports[i]);
                        const PixelViewport b = apply_viewport(destination, next.viewports[i]);
                        largest =
                            std::max({largest, 1.0 * std::abs(a.x - b.x), 1.0 * std::abs(a.y - b.y),
                                      1.0 * std::abs(a.w - b.w), 1.0 * std::abs(a.h - b.h)});
                    }
                }
                split = next;
            }
            std::cout << "[ load_equalizer ] " << mode_name(mode) << " " << n
                      << " children: largest boundary move in 50 converged frames " << largest
                      << (mode == Mode::db ? " of the range\n" : " pixels\n");
            if (mode == Mode::db) {
                EXPECT_LT(largest, 1e-4) << n << " children";
            } else {
                EXPECT_LT(largest, 1) << mode_name(mode) << " " << n << " children";
            }
        }
    }
}

// ---- damping -----------------------------------------------------------------

// Two halves measured at 3 and 1: the density is 6 on the first half and 2 on
// the second, so equal cost (2 each) puts the boundary at 1/3.
std::vector<LoadSample> three_to_one(Mode mode) {
    if (mode == Mode::db) return {{{}, {0, .5}, 3}, {{}, {.5, 1}, 1}};
    return {{{0, 0, .5, 1}, {}, 3}, {{.5, 0, .5, 1}, {}, 1}};
}

TEST(LoadEqualizer, DampingNearOneHoldsTheSplitNearlyStill) {
    const auto db =
        equalize_load(initial_split(Mode::db, 2), three_to_one(Mode::db), settings(Mode::db, .99));
    // 1e-12: one blend in doubles of exact values; 1% of the way to 1/3.
    EXPECT_NEAR(db.split.ranges[0].end, .5 + .01 * (1.0 / 3 - .5), 1e-12);
}

// Equalizer applies damping only below 1; its stress configs write
// `damping 1` for an undamped equalizer.
TEST(LoadEqualizer, DampingOneSwitchesDampingOffAsEqualizerDoes) {
    const auto one =
        equalize_load(initial_split(Mode::db, 2), three_to_one(Mode::db), settings(Mode::db, 1));
    const auto zero =
        equalize_load(initial_split(Mode::db, 2), three_to_one(Mode::db), settings(Mode::db, 0));
    EXPECT_EQ(one.split.ranges, zero.split.ranges);
}

TEST(LoadEqualizer, DampingZeroJumpsToThePrediction) {
    const auto db =
        equalize_load(initial_split(Mode::db, 2), three_to_one(Mode::db), settings(Mode::db, 0));
    // 1e-12: the boundary is one interpolation in doubles away from 1/3.
    EXPECT_NEAR(db.split.ranges[0].end, 1.0 / 3, 1e-12);
    const auto columns = equalize_load(initial_split(Mode::vertical, 2),
                                       three_to_one(Mode::vertical), settings(Mode::vertical, 0));
    EXPECT_EQ(apply_viewport(destination, columns.split.viewports[0]),
              (PixelViewport{0, 0, 427, 1024}));  // 1280 / 3 = 426.67, rounded to a pixel
}

TEST(LoadEqualizer, DampingBetweenBlendsOldAndPredictedBoundaries) {
    for (const double damping : {.25, .5, .75}) {
        const auto db = equalize_load(initial_split(Mode::db, 2), three_to_one(Mode::db),
                                      settings(Mode::db, damping));
        // 1e-12: one blend in doubles of exact values.
        EXPECT_NEAR(db.split.ranges[0].end, .5 + (1 - damping) * (1.0 / 3 - .5), 1e-12);
        const auto columns =
            equalize_load(initial_split(Mode::vertical, 2), three_to_one(Mode::vertical),
                          settings(Mode::vertical, damping));
        const int expected =
            static_cast<int>(std::lround(640 + (1 - damping) * (1280.0 / 3 - 640)));
        EXPECT_EQ(apply_viewport(destination, columns.split.viewports[0]).w, expected);
    }
}

// With config latency 1 the frame measured was planned with the split before
// the current one; the samples say which share each child drew, so the
// equalizer still converges.
TEST(LoadEqualizer, ConvergesWithOneFrameOfLatency) {
    Scene scene;
    for (const Mode mode : {Mode::two_d, Mode::db}) {
        for (const std::size_t n : {2u, 4u, 7u}) {
            EqualizerSplit drawing = initial_split(mode, n);
            EqualizerSplit split = drawing;
            std::vector<LoadSample> previous;
            for (int frame = 0; frame < 30; ++frame) {
                const auto samples = measure(scene, drawing, mode);
                drawing = split;
                split = equalize_load(split, samples, settings(mode), previous).split;
                previous = samples;
                expect_partition(split, mode, n);
            }
            const double last = imbalance(measure(scene, split, mode));
            std::cout << "[ load_equalizer ] latency 1, " << mode_name(mode) << " " << n
                      << " children: imbalance after 30 frames " << last << "\n";
            EXPECT_LE(last, 1.15) << mode_name(mode) << " " << n << " children";
        }
    }
}

// Measured times jitter. With 5% seeded noise on every time the equalizer
// keeps the split near the balance: it does not wander off or diverge.
TEST(LoadEqualizer, NoisyTimesStayNearTheBalance) {
    Scene scene;
    std::mt19937 random(7);
    std::uniform_real_distribution<double> noise(.95, 1.05);
    for (const Mode mode : {Mode::two_d, Mode::db, Mode::vertical}) {
        for (const std::size_t n : {2u, 4u, 7u}) {
            EqualizerSplit split = initial_split(mode, n);
            std::vector<LoadSample> previous;
            std::vector<double> imbalances;
            for (int frame = 0; frame < 60; ++frame) {
                auto samples = measure(scene, split, mode);
                // The true imbalance, before the noise the equalizer sees.
                if (frame >= 10) imbalances.push_back(imbalance(samples));
                for (LoadSample& sample : samples) sample.time *= noise(random);
                split = equalize_load(split, samples, settings(mode), previous).split;
                previous = samples;
                expect_partition(split, mode, n);
            }
            std::sort(imbalances.begin(), imbalances.end());
            const double median = imbalances[imbalances.size() / 2];
            std::cout << "[ load_equalizer ] 5% noise, " << mode_name(mode) << " " << n
                      << " children: imbalance in frames 10-59 median " << median << ", worst "
                      << imbalances.back() << "\n";
            // The noise of two times compared is up to 1.05 / .95 = 1.105,
            // and the model turns it into a larger boundary move where the
            // peak makes the density at the boundary several times the
            // average of the share beside it; measured worst cases are 1.3 to
            // 1.7 on this scene, against 17 to 47 before equalizing. The bounds
            // say "stays near", not "as good as without noise".
            EXPECT_LE(median, 1.25) << mode_name(mode) << " " << n << " children";
            EXPECT_LE(imbalances.back(), 2.0) << mode_name(mode) << " " << n << " children";
        }
    }
}

// Times that are already equal are the balance: the split stays, whatever
// damping.
// A view equalizer's usage weights the balance: a child with half of its
// pipe is to take half the time of one with a whole pipe, so on an even
// cost the undamped range boundary lands at 2/3.
TEST(LoadEqualizer, UsageWeightsTheBalance) {
    LoadEqualizerSettings s = settings(Mode::db, 0);
    s.usage = {1, .5};
    const EqualizerSplit split = initial_split(Mode::db, 2);
    const std::vector<LoadSample> samples{{{}, split.ranges[0], 1}, {{}, split.ranges[1], 1}};
    const auto next = equalize_load(split, samples, s);
    ASSERT_TRUE(next.ignored.empty()) << next.ignored;
    EXPECT_NEAR(next.split.ranges[0].end, 2. / 3, 1e-12);
    s.usage = {1, 0};
    EXPECT_THROW(equalize_load(split, samples, s), std::invalid_argument);
    s.usage = {1};
    EXPECT_THROW(equalize_load(split, samples, s), std::invalid_argument);
}

TEST(LoadEqualizer, EqualTimesKeepTheSplit) {
    for (const Mode mode : {Mode::two_d, Mode::db, Mode::vertical, Mode::horizontal}) {
        EqualizerSplit split = initial_split(mode, 5);
        std::vector<LoadSample> samples;
        for (std::size_t i = 0; i < 5; ++i) {
            samples.push_back(mode == Mode::db ? LoadSample{{}, split.ranges[i], 2}
                                               : LoadSample{drawn(split.viewports[i]), {}, 2});
        }
        const auto next = equalize_load(split, samples, settings(mode, 0));
        expect_partition(next.split, mode, 5);
        for (std::size_t i = 0; i < 5; ++i) {
            if (mode == Mode::db) {
                // 1e-12: the boundary comes back through one interpolation.
                EXPECT_NEAR(next.split.ranges[i].end, split.ranges[i].end, 1e-12);
            } else {
                EXPECT_EQ(apply_viewport(destination, next.split.viewports[i]),
                          apply_viewport(destination, split.viewports[i]));
            }
        }
    }
}

// A cost spread evenly over the image, measured on an uneven split: the
// prediction is the even split, and damping 0 goes there in one frame.
TEST(LoadEqualizer, EvenCostFromAnUnevenSplitJumpsToTheEvenSplit) {
    const EqualizerSplit uneven{{}, {{0, .2}, {.2, 1}}};
    const auto next =
        equalize_load(uneven, {{{{}, {0, .2}, .2}, {{}, {.2, 1}, .8}}}, settings(Mode::db, 0));
    // 1e-12: one interpolation in doubles of exact values.
    EXPECT_NEAR(next.split.ranges[0].end, .5, 1e-12);
}

// The frame before helps only when it can be trusted: a broken one is left
// out and the step is the one-frame step.
TEST(LoadEqualizer, UnusablePreviousFrameIsLeftOut) {
    const EqualizerSplit split = initial_split(Mode::db, 2);
    const auto samples = three_to_one(Mode::db);
    const std::vector<LoadSample> broken{{{}, {0, .3}, std::nan("")}, {{}, {.3, 1}, 1}};
    const auto with = equalize_load(split, samples, settings(Mode::db), broken);
    const auto without = equalize_load(split, samples, settings(Mode::db));
    EXPECT_EQ(with.ignored, "");
    EXPECT_EQ(with.split.ranges, without.split.ranges);
}

// ---- bad measurements -------------------------------------------------------

TEST(LoadEqualizer, NanNegativeOrInfiniteTimeIgnoresTheFrame) {
    const EqualizerSplit split = initial_split(Mode::db, 3);
    for (const double bad : {std::nan(""), -1.0, std::numeric_limits<double>::infinity()}) {
        std::vector<LoadSample> samples{
            {{}, split.ranges[0], 1}, {{}, split.ranges[1], bad}, {{}, split.ranges[2], 1}};
        const auto next = equalize_load(split, samples, settings(Mode::db));
        EXPECT_THAT(next.ignored, HasSubstr("child 1: time"));
        EXPECT_THAT(next.ignored, HasSubstr("expected a finite time >= 0"));
        EXPECT_EQ(next.split.ranges, split.ranges);
    }
}

TEST(LoadEqualizer, MissingSampleIgnoresTheFrame) {
    const EqualizerSplit split = initial_split(Mode::two_d, 3);
    const std::vector<LoadSample> samples{{split.viewports[0], {}, 1}, {split.viewports[1], {}, 2}};
    const auto next = equalize_load(split, samples, settings(Mode::two_d));
    EXPECT_EQ(next.ignored, "2 samples for 3 children");
    expect_partition(next.split, Mode::two_d, 3);
    for (std::size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(apply_viewport(destination, next.split.viewports[i]),
                  apply_viewport(destination, split.viewports[i]));
    }
}

TEST(LoadEqualizer, AllZeroTimesIgnoreTheFrame) {
    const EqualizerSplit split = initial_split(Mode::db, 2);
    const auto next =
        equalize_load(split, {{{{}, {0, .5}, 0}, {{}, {.5, 1}, 0}}}, settings(Mode::db));
    EXPECT_EQ(next.ignored, "every time is zero");
    EXPECT_EQ(next.split.ranges, split.ranges);
}

TEST(LoadEqualizer, SharesThatDoNotTileIgnoreTheFrame) {
    const EqualizerSplit split = initial_split(Mode::db, 2);
    const auto gap =
        equalize_load(split, {{{{}, {0, .4}, 1}, {{}, {.5, 1}, 1}}}, settings(Mode::db));
    EXPECT_THAT(gap.ignored, HasSubstr("gap or overlap at 0.4"));
    const EqualizerSplit tiles = initial_split(Mode::vertical, 2);
    const auto overlap = equalize_load(tiles, {{{{0, 0, .6, 1}, {}, 1}, {{.5, 0, .5, 1}, {}, 1}}},
                                       settings(Mode::vertical));
    EXPECT_THAT(overlap.ignored, HasSubstr("children 0 and 1 overlap"));
    const auto outside = equalize_load(tiles, {{{{0, 0, .5, 1}, {}, 1}, {{.5, 0, .6, 1}, {}, 1}}},
                                       settings(Mode::vertical));
    EXPECT_THAT(outside.ignored, HasSubstr("child 1: viewport [0.5 0 0.6 1]"));
}

// A child that drew in no time had nothing to draw: it is given more, and the
// split stays a partition.
TEST(LoadEqualizer, ZeroTimeChildGetsALargerShare) {
    const EqualizerSplit split = initial_split(Mode::db, 3);
    const auto next = equalize_load(
        split, {{{{}, split.ranges[0], 1}, {{}, split.ranges[1], 0}, {{}, split.ranges[2], 1}}},
        settings(Mode::db));
    EXPECT_EQ(next.ignored, "");
    expect_partition(next.split, Mode::db, 3);
    EXPECT_GT(next.split.ranges[1].end - next.split.ranges[1].start, 1.0 / 3);
}

// Seeded: any mix of tiny, huge and zero times, in any mode, still gives a
// partition with every tile at least a pixel and every range at least
// minimum_range.
TEST(LoadEqualizer, ArbitraryTimesAlwaysGiveAPartition) {
    std::mt19937 random(20261213);
    std::uniform_int_distribution<int> mode_of(0, 3);
    std::uniform_int_distribution<std::size_t> children_of(1, 9);
    std::uniform_real_distribution<double> exponent(-12, 12);
    std::bernoulli_distribution zero(.2);
    const Mode modes[] = {Mode::two_d, Mode::db, Mode::vertical, Mode::horizontal};
    for (int run = 0; run < 50; ++run) {
        const Mode mode = modes[mode_of(random)];
        const std::size_t n = children_of(random);
        const double damping = std::uniform_real_distribution<double>(0, 1)(random);
        EqualizerSplit split = initial_split(mode, n);
        std::vector<LoadSample> previous;
        for (int frame = 0; frame < 20; ++frame) {
            std::vector<LoadSample> samples;
            for (std::size_t i = 0; i < n; ++i) {
                const double time = zero(random) ? 0 : std::pow(10.0, exponent(random));
                samples.push_back(mode == Mode::db
                                      ? LoadSample{{}, split.ranges[i], time}
                                      : LoadSample{drawn(split.viewports[i]), {}, time});
            }
            split = equalize_load(split, samples, settings(mode, damping), previous).split;
            previous = samples;
            expect_partition(split, mode, n);
            if (HasFailure()) {
                FAIL() << mode_name(mode) << " " << n << " children, run " << run << " frame "
                       << frame;
            }
        }
    }
}

TEST(LoadEqualizer, SmallestDestinationGivesEveryChildOnePixel) {
    LoadEqualizerSettings s = settings(Mode::vertical, 0);
    s.destination = {0, 0, 7, 1};
    const EqualizerSplit split = initial_split(Mode::vertical, 7);
    std::vector<LoadSample> samples;
    for (std::size_t i = 0; i < 7; ++i)
        samples.push_back({split.viewports[i], {}, i == 0 ? 1e6 : 1});
    const auto next = equalize_load(split, samples, s);
    for (std::size_t i = 0; i < 7; ++i) {
        EXPECT_EQ(apply_viewport(s.destination, next.split.viewports[i]),
                  (PixelViewport{static_cast<int>(i), 0, 1, 1}));
    }
}

TEST(LoadEqualizer, MinimumTileIsKept) {
    LoadEqualizerSettings s = settings(Mode::two_d, 0);
    s.minimum_width = 64;
    s.minimum_height = 32;
    Scene scene;
    scene.sigma = .01;  // nearly all the cost in a few pixels: the corner tile wants to shrink
    EqualizerSplit split = initial_split(Mode::two_d, 4);
    for (int frame = 0; frame < 10; ++frame) {
        split = equalize_load(split, measure(scene, split, Mode::two_d), s).split;
        for (const Viewport& v : split.viewports) {
            const PixelViewport tile = apply_viewport(destination, v);
            EXPECT_GE(tile.w, 64);
            EXPECT_GE(tile.h, 32);
        }
    }
}

// ---- what is not a measurement ----------------------------------------------

TEST(LoadEqualizer, DampingOutsideZeroToOneThrows) {
    for (const double damping : {-.1, 1.5, std::nan("")}) {
        EXPECT_THAT(
            [&] {
                equalize_load(initial_split(Mode::db, 2), three_to_one(Mode::db),
                              settings(Mode::db, damping));
            },
            testing::ThrowsMessage<std::invalid_argument>(HasSubstr("expected a value in [0 1]")));
    }
}

TEST(LoadEqualizer, DestinationTooSmallThrows) {
    LoadEqualizerSettings s = settings(Mode::two_d);
    s.destination = {0, 0, 3, 100};
    EXPECT_THAT([&] { equalize_load(initial_split(Mode::two_d, 7), {}, s); },
                testing::ThrowsMessage<std::invalid_argument>(
                    HasSubstr("3x100 pixels is too small for 7 children; expected at least 4x2")));
}

TEST(LoadEqualizer, CurrentSplitOutsideTheLayoutThrows) {
    EqualizerSplit rows = initial_split(Mode::horizontal, 2);
    EXPECT_THAT([&] { equalize_load(rows, {}, settings(Mode::vertical)); },
                testing::ThrowsMessage<std::invalid_argument>(
                    HasSubstr("is not where the layout of 2 children puts it")));
    EqualizerSplit gap{{}, {{0, .4}, {.5, 1}}};
    EXPECT_THAT([&] { equalize_load(gap, {}, settings(Mode::db)); },
                testing::ThrowsMessage<std::invalid_argument>(
                    HasSubstr("current range 1 is [0.5 1]; expected it to start at 0.4")));
    EXPECT_THAT([&] { equalize_load(rows, {}, settings(Mode::db)); },
                testing::ThrowsMessage<std::invalid_argument>(
                    HasSubstr("expected 0 ranges, one per child")));
}

TEST(LoadEqualizer, SettingsComeFromTheConfigsBlock) {
    Equalizer equalizer;
    equalizer.mode = Mode::db;
    equalizer.damping = .25;
    const LoadEqualizerSettings s = load_equalizer_settings(equalizer, {0, 0, 640, 480});
    EXPECT_EQ(s.mode, Mode::db);
    EXPECT_EQ(s.damping, .25);
    EXPECT_EQ(s.destination, (PixelViewport{0, 0, 640, 480}));
    const LoadEqualizerSettings defaults = load_equalizer_settings(Equalizer{}, {0, 0, 640, 480});
    EXPECT_EQ(defaults.mode, Mode::two_d);
    EXPECT_EQ(defaults.damping, default_damping);
}

}  // namespace
}  // namespace tessera::core
