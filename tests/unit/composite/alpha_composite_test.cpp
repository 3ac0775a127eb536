#include "tessera/composite/alpha_composite.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include "tessera/composite/half.hpp"
#include "tessera/composite/roi.hpp"
#include "test_images.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

Image rgba8_pixels(const std::vector<std::array<std::uint8_t, 4>>& pixels) {
    Image image = make_image({0, 0, static_cast<int>(pixels.size()), 1}, ColorFormat::rgba8, false);
    for (std::size_t i = 0; i < pixels.size(); ++i) {
        std::copy(pixels[i].begin(), pixels[i].end(),
                  image.color.begin() + static_cast<long>(4 * i));
    }
    update_roi(image);
    return image;
}

// Premultiplied random pixels with alpha in [alpha_min, 255].
Image random_slab(PixelViewport viewport, std::mt19937& rng, int alpha_min) {
    Image image = make_image(viewport, ColorFormat::rgba8, false);
    for (std::size_t i = 0; i < image.color.size(); i += 4) {
        const auto a = static_cast<int>(alpha_min + rng() % static_cast<unsigned>(256 - alpha_min));
        for (int c = 0; c < 3; ++c) image.color[i + c] = static_cast<std::uint8_t>(rng() % (a + 1));
        image.color[i + 3] = static_cast<std::uint8_t>(a);
    }
    update_roi(image);
    return image;
}

std::vector<CompositeInput> in_order(const std::vector<Image>& images) {
    std::vector<CompositeInput> inputs;
    for (std::size_t i = 0; i < images.size(); ++i)
        inputs.push_back({&images[i], static_cast<int>(i)});
    return inputs;
}

// "over" back to front in double precision, in units of 8-bit steps.
std::vector<double> exact_composite(const std::vector<Image>& slabs) {
    std::vector<double> acc(slabs[0].color.size());
    for (std::size_t i = 0; i < acc.size(); ++i) acc[i] = slabs[0].color[i];
    for (std::size_t k = 1; k < slabs.size(); ++k) {
        const auto& f = slabs[k].color;
        for (std::size_t p = 0; p < acc.size(); p += 4) {
            const double inverse = (255.0 - f[p + 3]) / 255.0;
            for (int c = 0; c < 4; ++c) acc[p + c] = f[p + c] + acc[p + c] * inverse;
        }
    }
    return acc;
}

TEST(AlphaComposite, EightBitOverRoundsExactlyForEveryPixelPair) {
    // Every valid premultiplied front pixel (c <= a) over every back value.
    std::vector<Image> pair(2);
    const int rows = 256 * 257 / 2;
    pair[0] = make_image({0, 0, 256, rows}, ColorFormat::rgba8, false);
    pair[1] = pair[0];
    int row = 0;
    for (int a = 0; a < 256; ++a) {
        for (int c = 0; c <= a; ++c, ++row) {
            for (int b = 0; b < 256; ++b) {
                const auto p = static_cast<std::size_t>(4 * (row * 256 + b));
                std::fill_n(pair[0].color.begin() + static_cast<long>(p), 4,
                            static_cast<std::uint8_t>(b));
                pair[1].color[p] = pair[1].color[p + 1] = pair[1].color[p + 2] =
                    static_cast<std::uint8_t>(c);
                pair[1].color[p + 3] = static_cast<std::uint8_t>(a);
            }
        }
    }
    update_roi(pair[0]);
    update_roi(pair[1]);
    Image out = make_image(pair[0].viewport, ColorFormat::rgba8, false);
    composite_alpha(in_order(pair), out, Accumulation::rgba8);
    for (std::size_t p = 0; p < out.color.size(); ++p) {
        const int a = pair[1].color[p - p % 4 + 3];
        const int expected = pair[1].color[p] + (pair[0].color[p] * (255 - a) + 127) / 255;
        ASSERT_EQ(out.color[p], expected) << "pixel " << p / 4;
    }
    // One "over" rounds once either way, so float accumulation into rgba8
    // (which the kernel may serve with the integer path) agrees, and so
    // does the float path proper, through an rgba32f destination.
    Image through_float = make_image(pair[0].viewport, ColorFormat::rgba8, false);
    composite_alpha(in_order(pair), through_float, Accumulation::float32);
    EXPECT_EQ(through_float.color, out.color);
    Image wide = make_image(pair[0].viewport, ColorFormat::rgba32f, false);
    composite_alpha(in_order(pair), wide, Accumulation::float32);
    EXPECT_EQ(convert_color(wide, ColorFormat::rgba8).color, out.color);
}

// The 8-bit kernel takes rows eight pixels at a time, then four, then one
// (as the CPU allows): every row width up to 40 and every row start lands
// pixels in each part, and each part rounds as the scalar formula does.
TEST(AlphaComposite, EightBitOverIsExactWhateverTheRowWidth) {
    std::mt19937 rng(11);
    for (int w = 1; w <= 40; ++w) {
        std::vector<Image> pair{random_slab({0, 0, w, 3}, rng, 0),
                                random_slab({0, 0, w, 3}, rng, 0)};
        Image out = make_image(pair[0].viewport, ColorFormat::rgba8, false);
        // A region that starts one pixel in: rows no longer start aligned.
        composite_alpha(in_order(pair), out, {1, 0, w - 1, 3}, Accumulation::rgba8);
        for (int y = 0; y < 3; ++y) {
            for (int x = 1; x < w; ++x) {
                const auto p = static_cast<std::size_t>(4 * (y * w + x));
                const int a = pair[1].color[p + 3];
                for (int c = 0; c < 4; ++c) {
                    const int expected =
                        pair[1].color[p + c] + (pair[0].color[p + c] * (255 - a) + 127) / 255;
                    ASSERT_EQ(out.color[p + c], expected)
                        << "width " << w << ", pixel " << x << "," << y << ", channel " << c;
                }
            }
        }
    }
}

TEST(AlphaComposite, BackToFrontInTheOrderGiven) {
    const Image back = rgba8_pixels({{255, 0, 0, 255}, {128, 0, 0, 128}});
    const Image front = rgba8_pixels({{0, 255, 0, 255}, {0, 0, 0, 0}});
    for (Accumulation accumulation : {Accumulation::rgba8, Accumulation::float32}) {
        Image out = make_image(back.viewport, ColorFormat::rgba8, false);
        // Passed front first: the order, not the sequence, decides.
        composite_alpha(std::vector<CompositeInput>{{&front, 1}, {&back, 0}}, out, accumulation);
        EXPECT_EQ(out.color, (std::vector<std::uint8_t>{0, 255, 0, 255, 128, 0, 0, 128}));
    }
}

TEST(AlphaComposite, ArrivalOrderDoesNotMatter) {
    std::mt19937 rng(31);
    std::vector<Image> slabs;
    for (int i = 0; i < 5; ++i) slabs.push_back(random_slab({0, 0, 19, 13}, rng, 0));
    std::vector<int> arrival(slabs.size());
    std::iota(arrival.begin(), arrival.end(), 0);
    Image expected = make_image(slabs[0].viewport, ColorFormat::rgba8, false);
    composite_alpha(in_order(slabs), expected, Accumulation::rgba8);
    do {
        std::vector<CompositeInput> inputs;
        for (int i : arrival) inputs.push_back({&slabs[static_cast<std::size_t>(i)], i});
        Image out = make_image(slabs[0].viewport, ColorFormat::rgba8, false);
        composite_alpha(inputs, out, Accumulation::rgba8, 2);
        ASSERT_EQ(out.color, expected.color);
    } while (std::next_permutation(arrival.begin(), arrival.end()));
}

// Each 8-bit "over" rounds once, an error of at most 1/2 step, and then
// scales the error so far by (255 - a) / 255 <= q = (255 - a_min) / 255.
// After slabs 1..63 the 8-bit result is within
//   0.5 * (1 + q + q^2 + ... + q^62) < 0.5 / (1 - q)
// steps of the exact composite; for a_min = 16 that is 7.9 steps. The
// float path keeps 24 bits, so it is within 1/2 step (its one rounding)
// plus 64 * 2^-24 * 255 of exact; 0.51 covers both.
TEST(AlphaComposite, SixtyFourSlabsIn8BitVersusFloatStayWithinTheDerivedBound) {
    constexpr int slabs_count = 64;
    constexpr int alpha_min = 16;
    std::mt19937 rng(64);
    std::vector<Image> slabs;
    for (int i = 0; i < slabs_count; ++i)
        slabs.push_back(random_slab({0, 0, 64, 64}, rng, alpha_min));
    const std::vector<double> exact = exact_composite(slabs);

    const double q = (255.0 - alpha_min) / 255.0;
    double bound = 0;
    for (int j = 0; j < slabs_count - 1; ++j) bound += 0.5 * std::pow(q, j);
    ASSERT_LT(bound, 8.0);

    Image eight = make_image(slabs[0].viewport, ColorFormat::rgba8, false);
    composite_alpha(in_order(slabs), eight, Accumulation::rgba8);
    Image wide = make_image(slabs[0].viewport, ColorFormat::rgba32f, false);
    composite_alpha(in_order(slabs), wide, Accumulation::float32);
    Image rounded_once = make_image(slabs[0].viewport, ColorFormat::rgba8, false);
    composite_alpha(in_order(slabs), rounded_once, Accumulation::float32);

    double eight_error = 0, float_error = 0, once_error = 0;
    for (std::size_t i = 0; i < exact.size(); ++i) {
        float v;
        std::memcpy(&v, wide.color.data() + 4 * i, 4);
        eight_error = std::max(eight_error, std::abs(eight.color[i] - exact[i]));
        float_error = std::max(float_error, std::abs(v * 255.0 - exact[i]));
        once_error = std::max(once_error, std::abs(rounded_once.color[i] - exact[i]));
    }
    EXPECT_LE(eight_error, bound);
    EXPECT_LE(float_error, 0.01);
    EXPECT_LE(once_error, 0.51);
    // The 8-bit path does lose accuracy here, so the bound is not vacuous.
    EXPECT_GT(eight_error, 1.0);
}

TEST(AlphaComposite, FloatAccumulationOfRgba16fAndRgba32fInputs) {
    std::mt19937 rng(5);
    std::vector<Image> slabs;
    for (int i = 0; i < 6; ++i) slabs.push_back(random_slab({0, 0, 33, 7}, rng, 0));
    const std::vector<double> exact = exact_composite(slabs);
    // Mixed formats: the float path loads each input in its own format.
    slabs[1] = convert_color(slabs[1], ColorFormat::rgba16f);
    slabs[2] = convert_color(slabs[2], ColorFormat::rgba32f);
    for (ColorFormat format : {ColorFormat::rgba16f, ColorFormat::rgba32f}) {
        Image out = make_image(slabs[0].viewport, format, false);
        composite_alpha(in_order(slabs), out, Accumulation::float32, 3);
        const Image as8 = convert_color(out, ColorFormat::rgba32f);
        for (std::size_t i = 0; i < exact.size(); ++i) {
            float v;
            std::memcpy(&v, as8.color.data() + 4 * i, 4);
            // rgba16f keeps 11 significant bits, so each conversion to it
            // errs by at most 2^-12 relative: 0.0625 of an 8-bit step at
            // 1.0. Slab 1 and, for rgba16f, the result convert once each.
            const double tolerance = format == ColorFormat::rgba16f ? 0.13 : 0.07;
            ASSERT_NEAR(v * 255.0, exact[i], tolerance) << to_string(format) << " " << i;
        }
    }
}

// The float path, vectorized or not, is one multiply and one add per value
// and input, in float: the same bits as doing so by hand, for rgba8,
// rgba16f and rgba32f inputs, every row width's tail, and a half infinity
// on the way.
TEST(AlphaComposite, FloatAccumulationEqualsOneOverPerValueBitForBit) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    for (int w = 1; w <= 19; ++w) {
        SCOPED_TRACE("width " + std::to_string(w));
        std::vector<Image> inputs;
        for (int k = 0; k < 4; ++k) {
            Image image = make_image({0, 0, w, 3}, ColorFormat::rgba32f, false);
            image.premultiplied = true;
            auto* values = reinterpret_cast<float*>(image.color.data());
            for (int p = 0; p < w * 3; ++p) {
                const float a = unit(rng);
                for (int c = 0; c < 3; ++c) values[4 * p + c] = a * unit(rng);
                values[4 * p + 3] = a;
            }
            update_roi(image);
            const ColorFormat format = k == 1   ? ColorFormat::rgba16f
                                       : k == 2 ? ColorFormat::rgba8
                                                : ColorFormat::rgba32f;
            inputs.push_back(convert_color(image, format));
        }
        // 0x7c00: +infinity in the red of one pixel of a half input.
        const std::uint16_t infinity = 0x7c00;
        std::memcpy(&inputs[1].color[8 * std::size_t(w - 1)], &infinity, 2);
        std::vector<CompositeInput> order;
        for (int k = 0; k < 4; ++k) order.push_back({&inputs[std::size_t(k)], k});
        Image out = make_image({0, 0, w, 3}, ColorFormat::rgba32f, false);
        composite_alpha(order, out, Accumulation::float32);
        auto value = [&](const Image& image, std::size_t i) {
            if (image.color_format == ColorFormat::rgba8) return float(image.color[i]) / 255.f;
            if (image.color_format == ColorFormat::rgba16f) {
                std::uint16_t h;
                std::memcpy(&h, &image.color[2 * i], 2);
                return half_to_float(h);
            }
            float f;
            std::memcpy(&f, &image.color[4 * i], 4);
            return f;
        };
        const auto* result = reinterpret_cast<const float*>(out.color.data());
        for (std::size_t p = 0; p < std::size_t(w * 3); ++p) {
            float acc[4];
            for (std::size_t c = 0; c < 4; ++c) acc[c] = value(inputs[0], 4 * p + c);
            for (std::size_t k = 1; k < 4; ++k) {
                const float inverse = 1.f - value(inputs[k], 4 * p + 3);
                for (std::size_t c = 0; c < 4; ++c) {
                    acc[c] = value(inputs[k], 4 * p + c) + acc[c] * inverse;
                }
            }
            for (std::size_t c = 0; c < 4; ++c) {
                ASSERT_EQ(std::bit_cast<std::uint32_t>(result[4 * p + c]),
                          std::bit_cast<std::uint32_t>(acc[c]))
                    << "pixel " << p << " channel " << c;
            }
        }
    }
}

// Rows rgba16f in and out blend in registers, four pixels at a time: the
// bits of one "over" per value in float, rounded to half once, for 1 to 6
// inputs, every width's tail, and the values the fast conversions treat
// otherwise (a signalling NaN, infinities) beside subnormals and -0.
TEST(AlphaComposite, HalfRowsBlendToTheBitsOfOneOverPerValueRoundedOnce) {
    std::mt19937 rng(23);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    for (std::size_t k = 1; k <= 6; ++k) {
        for (int w = 1; w <= 13; ++w) {
            SCOPED_TRACE(std::to_string(k) + " inputs, width " + std::to_string(w));
            std::vector<Image> inputs;
            for (std::size_t i = 0; i < k; ++i) {
                Image image = make_image({0, 0, w, 2}, ColorFormat::rgba32f, false);
                image.premultiplied = true;
                auto* values = reinterpret_cast<float*>(image.color.data());
                for (int p = 0; p < w * 2; ++p) {
                    const float a = unit(rng);
                    for (int c = 0; c < 3; ++c) values[4 * p + c] = a * unit(rng);
                    values[4 * p + 3] = a;
                }
                update_roi(image);
                inputs.push_back(convert_color(image, ColorFormat::rgba16f));
            }
            auto put = [&](std::size_t input, std::size_t value, std::uint16_t h) {
                std::memcpy(&inputs[input % k].color[2 * (value % (8 * std::size_t(w)))], &h, 2);
            };
            put(0, 1, 0x0001);              // the smallest subnormal
            put(1, 6, 0x8000);              // -0
            put(k - 1, 4 * 5 + 2, 0x7d01);  // a signalling NaN
            put(k / 2, 4 * 9 + 3, 0xfc00);  // -infinity as an alpha
            std::vector<CompositeInput> order;
            for (std::size_t i = 0; i < k; ++i) order.push_back({&inputs[i], int(i)});
            Image out = make_image({0, 0, w, 2}, ColorFormat::rgba16f, false);
            composite_alpha(order, out, Accumulation::float32);
            auto value = [&](const Image& image, std::size_t i) {
                std::uint16_t h;
                std::memcpy(&h, &image.color[2 * i], 2);
                return half_to_float(h);
            };
            for (std::size_t p = 0; p < std::size_t(w * 2); ++p) {
                float acc[4];
                for (std::size_t c = 0; c < 4; ++c) acc[c] = value(inputs[0], 4 * p + c);
                for (std::size_t i = 1; i < k; ++i) {
                    const float inverse = 1.f - value(inputs[i], 4 * p + 3);
                    for (std::size_t c = 0; c < 4; ++c) {
                        acc[c] = value(inputs[i], 4 * p + c) + acc[c] * inverse;
                    }
                }
                for (std::size_t c = 0; c < 4; ++c) {
                    std::uint16_t got;
                    std::memcpy(&got, &out.color[2 * (4 * p + c)], 2);
                    ASSERT_EQ(got, float_to_half(acc[c])) << "pixel " << p << " channel " << c;
                }
            }
        }
    }
}

TEST(AlphaComposite, OddImageSizesAndThreadCountsAgree) {
    std::mt19937 rng(77);
    for (auto [w, h] : {std::pair{1, 1}, std::pair{1, 29}, std::pair{45, 3}, std::pair{101, 67}}) {
        std::vector<Image> slabs;
        for (int i = 0; i < 3; ++i) slabs.push_back(random_slab({0, 0, w, h}, rng, 0));
        for (Accumulation accumulation : {Accumulation::rgba8, Accumulation::float32}) {
            Image one = make_image(slabs[0].viewport, ColorFormat::rgba8, false);
            composite_alpha(in_order(slabs), one, accumulation, 1);
            for (int threads : {2, 7}) {
                Image many = make_image(slabs[0].viewport, ColorFormat::rgba8, false);
                composite_alpha(in_order(slabs), many, accumulation, threads);
                EXPECT_EQ(many.color, one.color) << w << "x" << h;
            }
        }
    }
}

TEST(AlphaComposite, BlankTilesGiveTransparentBlackAndAnEmptyRoi) {
    const Image blank = make_image({0, 0, 17, 9}, ColorFormat::rgba8, false);
    std::mt19937 rng(1);
    Image out = random_slab({0, 0, 17, 9}, rng, 1);
    composite_alpha(std::vector<CompositeInput>{{&blank, 0}, {&blank, 1}}, out,
                    Accumulation::float32);
    EXPECT_TRUE(out.roi.empty());
    EXPECT_EQ(out.color, blank.color);
}

TEST(AlphaComposite, RoisInDifferentCornersAreBothKept) {
    Image a = make_image({0, 0, 40, 40}, ColorFormat::rgba8, false);
    Image b = a;
    std::fill_n(a.color.begin(), 4, std::uint8_t{200});
    std::fill_n(b.color.end() - 4, 4, std::uint8_t{100});
    update_roi(a);
    update_roi(b);
    Image out = make_image(a.viewport, ColorFormat::rgba8, false);
    composite_alpha(std::vector<CompositeInput>{{&a, 0}, {&b, 1}}, out, Accumulation::rgba8);
    EXPECT_EQ(out.color[0], 200);
    EXPECT_EQ(out.color[out.color.size() - 1], 100);
    EXPECT_EQ(out.roi, (PixelViewport{0, 0, 40, 40}));
}

TEST(PremultipliedAlpha, EveryValidRgba8PixelSurvivesStraightAndBack) {
    Image image = make_image({0, 0, 256 * 257 / 2, 1}, ColorFormat::rgba8, false);
    std::size_t i = 0;
    for (int a = 0; a < 256; ++a) {
        for (int c = 0; c <= a; ++c, ++i) {
            image.color[4 * i] = image.color[4 * i + 1] = image.color[4 * i + 2] =
                static_cast<std::uint8_t>(c);
            image.color[4 * i + 3] = static_cast<std::uint8_t>(a);
        }
    }
    Image round_trip = image;
    unpremultiply(round_trip);
    EXPECT_FALSE(round_trip.premultiplied);
    premultiply(round_trip);
    EXPECT_TRUE(round_trip.premultiplied);
    EXPECT_EQ(round_trip.color, image.color);
}

TEST(PremultipliedAlpha, Rgba8AtAlphaZeroAndOneStep) {
    // Straight colors at alpha 0 and 1/255.
    Image straight = rgba8_pixels({{200, 100, 0, 0}, {255, 128, 127, 1}, {0, 0, 0, 1}});
    straight.premultiplied = false;
    premultiply(straight);
    // Alpha 0 leaves no color; at alpha 1/255 c * 1 / 255 rounds to 1 from
    // 128 up and to 0 below.
    EXPECT_EQ(straight.color, (std::vector<std::uint8_t>{0, 0, 0, 0, 1, 1, 0, 1, 0, 0, 0, 1}));
    unpremultiply(straight);
    // Back to straight, the one step of color is all there is: 0 or 255.
    EXPECT_EQ(straight.color, (std::vector<std::uint8_t>{0, 0, 0, 0, 255, 255, 0, 1, 0, 0, 0, 1}));
}

TEST(PremultipliedAlpha, FloatAtAlphaZeroAndOneStep) {
    Image image = make_image({0, 0, 2, 1}, ColorFormat::rgba32f, false);
    image.premultiplied = false;
    const float step = 1.f / 255.f;
    const float pixels[8] = {0.7f, 0.2f, 1.f, 0.f, 0.5f, 1.f, 0.25f, step};
    std::memcpy(image.color.data(), pixels, sizeof pixels);
    premultiply(image);
    float out[8];
    std::memcpy(out, image.color.data(), sizeof out);
    EXPECT_EQ(out[0], 0.f);
    EXPECT_EQ(out[4], 0.5f * step);
    unpremultiply(image);
    std::memcpy(out, image.color.data(), sizeof out);
    EXPECT_EQ(out[0], 0.f);  // alpha 0: no color to recover, 0 by definition
    EXPECT_FLOAT_EQ(out[4], 0.5f);
    EXPECT_FLOAT_EQ(out[5], 1.f);
    EXPECT_FLOAT_EQ(out[6], 0.25f);
}

TEST(AlphaComposite, BorrowedInputsAreReadWhereTheyLie) {
    std::mt19937 rng(41);
    std::vector<Image> own;
    for (int i = 0; i < 3; ++i) own.push_back(random_slab({0, 0, 29, 17}, rng, 0));
    std::vector<Image> borrowed;
    for (const Image& image : own) borrowed.push_back(testing::lent(image));
    for (Accumulation accumulation : {Accumulation::rgba8, Accumulation::float32}) {
        Image expected = make_image(own[0].viewport, ColorFormat::rgba8, false);
        composite_alpha(in_order(own), expected, accumulation);
        Image out = make_image(own[0].viewport, ColorFormat::rgba8, false);
        composite_alpha(in_order(borrowed), out, accumulation);
        EXPECT_EQ(out.color, expected.color);
        for (const Image& image : borrowed) EXPECT_TRUE(testing::still_lent(image));
    }
}

TEST(AlphaComposite, RefusesWhatItCannotComposite) {
    Image straight = rgba8_pixels({{1, 2, 3, 4}});
    straight.premultiplied = false;
    const Image good = rgba8_pixels({{1, 2, 3, 4}});
    const Image wide = convert_color(good, ColorFormat::rgba32f);
    Image out = make_image(good.viewport, ColorFormat::rgba8, false);
    try {
        composite_alpha(std::vector<CompositeInput>{{&good, 0}, {&straight, 1}}, out,
                        Accumulation::float32);
        FAIL() << "accepted straight alpha";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("input of order 1 has straight alpha"));
    }
    EXPECT_THROW(composite_alpha(std::vector<CompositeInput>{{&good, 0}, {&wide, 1}}, out,
                                 Accumulation::rgba8),
                 std::invalid_argument);
    Image grey =
        make_image(good.viewport, ColorFormat::rgba8, false, {{0.5f, 0.5f, 0.5f, 1.f}, 1.f});
    EXPECT_THROW(
        composite_alpha(std::vector<CompositeInput>{{&good, 0}}, grey, Accumulation::rgba8),
        std::invalid_argument);
    Image with_depth = make_image(good.viewport, ColorFormat::rgba8, true);
    EXPECT_THROW(
        composite_alpha(std::vector<CompositeInput>{{&good, 0}}, with_depth, Accumulation::rgba8),
        std::invalid_argument);
}

}  // namespace
}  // namespace tessera::composite
