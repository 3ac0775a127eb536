// Deterministic planes for the codec tests, benchmarks and the accuracy
// tool: rendered-looking frames (smooth shading, hard edges, a background,
// a little noise), random bytes, and the error measures they report.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "tessera/composite/codec.hpp"
#include "tessera/composite/codec_header.hpp"

namespace tessera::composite::frames {

struct Sphere {
    double cx, cy, r;  // in pixels
    double red, green, blue;
    double z;  // eye distance of the center
};

// A few spheres over a checkered ground plane, the way a scene looks from
// a render pipe; positions scale with the frame so every size looks alike.
inline std::vector<Sphere> scene_spheres(std::uint32_t w, std::uint32_t h) {
    const double s = std::min(w, h);
    return {{0.30 * w, 0.55 * h, 0.22 * s, 0.85, 0.30, 0.25, 6.0},
            {0.62 * w, 0.45 * h, 0.28 * s, 0.25, 0.55, 0.85, 7.5},
            {0.80 * w, 0.70 * h, 0.12 * s, 0.90, 0.80, 0.30, 5.0}};
}

// The sphere seen at a pixel, if any, and its unit normal there.
struct Hit {
    int sphere = -1;
    double nx = 0, ny = 0, nz = 0;
};

inline Hit hit_sphere(const std::vector<Sphere>& spheres, double x, double y) {
    Hit hit;
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < spheres.size(); ++i) {
        const auto& s = spheres[i];
        const double dx = (x - s.cx) / s.r, dy = (y - s.cy) / s.r;
        const double rr = dx * dx + dy * dy;
        if (rr >= 1.0) continue;
        const double z = std::sqrt(1.0 - rr);
        const double eye = s.z - z * 0.5;
        if (eye < nearest) {
            nearest = eye;
            hit = {static_cast<int>(i), dx, dy, z};
        }
    }
    return hit;
}

// rgba8, rows bottom-up, opaque: gradient background, checkered ground in
// the lower third, Lambert + specular spheres, +-2 levels of seeded noise
// on geometry (the dithering and texture a real render has).
inline std::vector<std::uint8_t> rendered_color(std::uint32_t w, std::uint32_t h,
                                                std::uint32_t seed = 1) {
    std::vector<std::uint8_t> out(std::size_t{w} * h * 4);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> noise(-2, 2);
    const auto spheres = scene_spheres(w, h);
    const double ground = 0.33 * h;
    const double cell = std::max(4.0, 0.06 * std::min(w, h));
    for (std::uint32_t y = 0; y < h; ++y) {
        for (std::uint32_t x = 0; x < w; ++x) {
            double r, g, b;
            bool geometry = true;
            const Hit hit = hit_sphere(spheres, x + 0.5, y + 0.5);
            const double nx = hit.nx, ny = hit.ny, nz = hit.nz;
            if (hit.sphere >= 0) {
                const auto& s = spheres[static_cast<std::size_t>(hit.sphere)];
                // Light from the upper left, in front.
                const double lambert = std::max(0.0, -0.4 * nx + 0.5 * ny + 0.77 * nz);
                const double spec = std::pow(std::max(0.0, 0.2 * nx + 0.3 * ny + 0.93 * nz), 40);
                r = 0.1 + 0.8 * lambert * s.red + 0.6 * spec;
                g = 0.1 + 0.8 * lambert * s.green + 0.6 * spec;
                b = 0.1 + 0.8 * lambert * s.blue + 0.6 * spec;
            } else if (y < ground) {
                const bool dark = (static_cast<int>(x / cell) + static_cast<int>(y / cell)) % 2;
                const double fade = 0.6 + 0.4 * (y / ground);
                r = g = b = (dark ? 0.25 : 0.7) * fade;
            } else {
                geometry = false;
                const double t = (y - ground) / (h - ground);
                r = 0.15 + 0.25 * t, g = 0.2 + 0.3 * t, b = 0.35 + 0.4 * t;
            }
            std::uint8_t* p = out.data() + (std::size_t{y} * w + x) * 4;
            const double c[3] = {r, g, b};
            for (int k = 0; k < 3; ++k) {
                const int v = static_cast<int>(std::lround(std::clamp(c[k], 0.0, 1.0) * 255.0)) +
                              (geometry ? noise(rng) : 0);
                p[k] = static_cast<std::uint8_t>(std::clamp(v, 0, 255));
            }
            p[3] = 255;
        }
    }
    return out;
}

// float32 window depth of the same scene: cleared to 1, the spheres and a
// ground plane that recedes toward the horizon, through a perspective
// projection with near 1 and far 20.
inline std::vector<float> rendered_depth(std::uint32_t w, std::uint32_t h) {
    constexpr double near = 1.0, far = 20.0;
    const auto window = [&](double eye) {
        return (1.0 / near - 1.0 / eye) / (1.0 / near - 1.0 / far);
    };
    std::vector<float> out(std::size_t{w} * h, 1.0f);
    const auto spheres = scene_spheres(w, h);
    const double ground = 0.33 * h;
    for (std::uint32_t y = 0; y < h; ++y) {
        for (std::uint32_t x = 0; x < w; ++x) {
            const Hit hit = hit_sphere(spheres, x + 0.5, y + 0.5);
            double eye = 0;
            if (hit.sphere >= 0) {
                const auto& s = spheres[static_cast<std::size_t>(hit.sphere)];
                eye = s.z - hit.nz * s.r / std::min(w, h) * 4.0;
            } else if (y < ground) {
                eye = 2.0 + 16.0 * (y / ground);
            } else {
                continue;
            }
            out[std::size_t{y} * w + x] = static_cast<float>(window(eye));
        }
    }
    return out;
}

inline std::vector<std::uint8_t> random_bytes(std::size_t count, std::uint32_t seed) {
    std::vector<std::uint8_t> out(count);
    std::mt19937 rng(seed);
    for (auto& b : out) b = static_cast<std::uint8_t>(rng());
    return out;
}

inline std::vector<std::uint8_t> depth_bytes(const std::vector<float>& depth) {
    std::vector<std::uint8_t> out(depth.size() * sizeof(float));
    std::memcpy(out.data(), depth.data(), out.size());
    return out;
}

inline std::vector<float> depth_values(std::span<const std::uint8_t> bytes) {
    std::vector<float> out(bytes.size() / sizeof(float));
    std::memcpy(out.data(), bytes.data(), out.size() * sizeof(float));
    return out;
}

// PSNR over R, G and B of rgba8 planes, in dB; infinite when equal. Alpha
// is left out: the lossy codec keeps it exact, and counting it would
// flatter the figure.
inline double psnr_rgb(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (i % 4 == 3) continue;
        const double d = static_cast<double>(a[i]) - static_cast<double>(b[i]);
        sum += d * d;
        ++n;
    }
    if (sum == 0) return std::numeric_limits<double>::infinity();
    return 10.0 * std::log10(255.0 * 255.0 / (sum / static_cast<double>(n)));
}

inline int max_abs_error(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
    int worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        worst = std::max(worst, std::abs(int{a[i]} - int{b[i]}));
    return worst;
}

// The largest depth difference in units of the depth range [0, 1].
inline double max_depth_error(const std::vector<float>& a, const std::vector<float>& b) {
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        worst = std::max(worst, std::abs(double{a[i]} - double{b[i]}));
    }
    return worst;
}

// A named plane for parameterized round trips. The pixels are made when a
// test asks, not when the suite is instantiated: every test process
// instantiates every suite.
struct PlaneCase {
    std::string name;
    PlaneShape shape;
    std::function<std::vector<std::uint8_t>()> make;
};

inline std::vector<std::uint8_t> rendered_color_float_bytes(std::uint32_t w, std::uint32_t h) {
    const auto bytes = rendered_color(w, h);
    std::vector<float> color(bytes.size());
    for (std::size_t i = 0; i < bytes.size(); ++i) color[i] = static_cast<float>(bytes[i] / 255.0);
    std::vector<std::uint8_t> out(color.size() * sizeof(float));
    std::memcpy(out.data(), color.data(), out.size());
    return out;
}

// Every plane a lossless codec must reproduce bit for bit: realistic and
// random content, each format, odd sizes, 1x1, and planes that are all
// clear value.
inline std::vector<PlaneCase> lossless_cases() {
    std::vector<PlaneCase> cases;
    const auto add = [&](std::string name, PlaneFormat f, std::uint32_t w, std::uint32_t h,
                         std::function<std::vector<std::uint8_t>()> make) {
        cases.push_back({std::move(name), PlaneShape{f, w, h}, std::move(make)});
    };
    add("rendered_rgba8_1280x1024", PlaneFormat::rgba8, 1280, 1024,
        [] { return rendered_color(1280, 1024); });
    add("rendered_rgba8_odd_333x187", PlaneFormat::rgba8, 333, 187,
        [] { return rendered_color(333, 187); });
    add("rendered_rgba32f_160x96", PlaneFormat::rgba32f, 160, 96,
        [] { return rendered_color_float_bytes(160, 96); });
    add("rendered_depth32f_321x203", PlaneFormat::depth32f, 321, 203,
        [] { return depth_bytes(rendered_depth(321, 203)); });
    std::uint32_t seed = 11;
    for (PlaneFormat f : {PlaneFormat::rgba8, PlaneFormat::rgba16f, PlaneFormat::rgba32f,
                          PlaneFormat::depth32f, PlaneFormat::depth24, PlaneFormat::depth16}) {
        const std::string format(to_string(f));
        for (const auto& [label, w, h] : {std::tuple{"64x48", 64u, 48u},
                                          {"odd_33x17", 33u, 17u},
                                          {"1x1", 1u, 1u},
                                          {"1x77", 1u, 77u}}) {
            const std::size_t size = std::size_t{w} * h * bytes_per_pixel(f);
            add("random_" + format + "_" + label, f, w, h,
                [size, s = seed++] { return random_bytes(size, s); });
        }
    }
    add("cleared_rgba8_64x64", PlaneFormat::rgba8, 64, 64,
        [] { return std::vector<std::uint8_t>(64 * 64 * 4); });
    add("cleared_depth32f_64x64", PlaneFormat::depth32f, 64, 64,
        [] { return depth_bytes(std::vector<float>(64 * 64, 1.0f)); });
    return cases;
}

// The encoding with its payload replaced and the header's payload size
// kept consistent, so a malformed payload reaches the codec's own checks.
inline std::vector<std::uint8_t> with_payload(std::span<const std::uint8_t> encoded,
                                              std::span<const std::uint8_t> payload) {
    EncodedHeader header = read_header(encoded);
    header.payload_size = payload.size();
    std::vector<std::uint8_t> out(encoded_header_size);
    write_header(header,
                 std::span<std::uint8_t, encoded_header_size>(out.data(), encoded_header_size));
    out.insert(out.end(), payload.begin(), payload.end());
    return out;
}

inline std::span<const std::uint8_t> payload_of(std::span<const std::uint8_t> encoded) {
    return encoded.subspan(encoded_header_size);
}

// The text of the CodecError that decoding throws, or "no error".
inline std::string decode_error(const Codec& codec, std::span<const std::uint8_t> encoded,
                                const PlaneShape& expected) {
    try {
        codec.decode(encoded, expected);
    } catch (const CodecError& e) {
        return e.what();
    }
    return "no error";
}

}  // namespace tessera::composite::frames
