// The sampling follows the hemisphere kernel of Crytek's SSAO as VTK's
// vtkSSAOPass draws it (samples denser near the pixel, a range check that
// keeps distant surfaces from occluding), on a depth buffer instead of a
// geometry buffer: positions come from the depth and the frustum, normals
// from the nearer of each pixel's neighbours in x and in y, so a normal
// does not bend across a depth discontinuity.
//
// What a pixel keeps is continuous in the depths. The surface behind a
// sample is interpolated between pixel centres, perspective-correct, but
// across an edge (a step of more than four radii) it is the nearest
// centre's. A sample's occlusion ramps in over a tenth of the radius
// instead of switching at the bias.
//
// Tiles of a frame are drawn through their own projections, and their
// depths differ from one window's in the last bits (measured: 18828 of
// 327680 pixels of the dragon at 640x512, by up to 6 units of 2^-24). A
// threshold at the bias and the nearest pixel's depth turned that into 172
// pixels of the dragon at 1280x1024 off by more than a level under 2D-4;
// the continuous rule leaves 20 (docs/effects.md).
#include "tessera/composite/ambient_occlusion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/composite/roi.hpp"
#include "tessera/composite/row_parallel.hpp"

namespace tessera::composite {
namespace {

struct Vec {
    double x = 0, y = 0, z = 0;
};
Vec operator+(Vec a, Vec b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec operator-(Vec a, Vec b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec operator*(double s, Vec a) { return {s * a.x, s * a.y, s * a.z}; }
double dot(Vec a, Vec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec cross(Vec a, Vec b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Vec normalized(Vec a) {
    const double n = std::sqrt(dot(a, a));
    return n > 0 ? (1 / n) * a : a;
}

// The kernel: points in the unit hemisphere around +z, more of them near
// its centre. From mt19937's words, which the standard fixes, rather than
// a distribution, whose results it does not.
std::vector<Vec> hemisphere(int size) {
    std::mt19937 words(20261224);
    auto unit = [&] { return double(words() >> 8) / double(1 << 24); };
    std::vector<Vec> kernel;
    kernel.reserve(std::size_t(size));
    while (int(kernel.size()) < size) {
        const Vec v{unit() * 2 - 1, unit() * 2 - 1, unit()};
        if (dot(v, v) > 1) continue;
        const double t = double(kernel.size()) / size;
        kernel.push_back((0.1 + 0.9 * t * t) * v);
    }
    return kernel;
}

double smoothstep(double t) {
    t = std::clamp(t, 0.0, 1.0);
    return t * t * (3 - 2 * t);
}

// An angle in [0, 2 pi) per pixel of the frame: a hash of its place, so
// that neighbouring pixels sample the hemisphere turned differently and
// the blur averages their noise out.
double turn(int x, int y) {
    std::uint32_t h = std::uint32_t(x) * 0x9E3779B1u ^ std::uint32_t(y) * 0x85EBCA77u;
    h ^= h >> 15;
    h *= 0x2C1B3C6Du;
    h ^= h >> 12;
    h *= 0x297A2D39u;
    h ^= h >> 15;
    return 6.283185307179586 * double(h >> 8) / double(1 << 24);
}

class Surface {
public:
    // `edge`: a depth step between neighbouring pixels beyond which they
    // lie on surfaces apart.
    Surface(const Image& frame, const core::PlanFrustum& f, double edge)
        : w_(frame.viewport.w),
          h_(frame.viewport.h),
          f_(f),
          edge_(edge),
          z_(std::size_t(w_) * h_),
          inverse_(z_.size()) {
        // Window depth to the view-space z of a perspective projection:
        // z_ndc = 2 d - 1, z = 2 f n / ((f - n) z_ndc - (f + n)).
        for (std::size_t i = 0; i < z_.size(); ++i) {
            const double ndc = 2.0 * frame.depth[i] - 1;
            z_[i] = 2 * f.far * f.near / ((f.far - f.near) * ndc - (f.far + f.near));
            inverse_[i] = 1 / z_[i];
        }
    }

    bool background(int x, int y, const Image& frame) const {
        return frame.depth[std::size_t(y) * w_ + x] >= 1;
    }
    double z(int x, int y) const { return z_[std::size_t(y) * w_ + x]; }
    double inverse(int x, int y) const { return inverse_[std::size_t(y) * w_ + x]; }
    // The view-space point of pixel (x, y)'s centre at its depth.
    Vec at(int x, int y) const {
        const double depth = z(x, y), scale = -depth / f_.near;
        return {(f_.left + (f_.right - f_.left) * (x + 0.5) / w_) * scale,
                (f_.bottom + (f_.top - f_.bottom) * (y + 0.5) / h_) * scale, depth};
    }
    // The view-space z of the frame's surface where a view-space point
    // projects, interpolated between the four pixel centres around it (the
    // outermost half pixel takes its pixel's); false for a point outside
    // the frame, of whose surface the frame knows nothing, or at or behind
    // the eye's near plane.
    bool surface_z(Vec p, double& found) const {
        if (p.z > -f_.near) return false;
        const double s = f_.near / -p.z;
        const double u = (p.x * s - f_.left) / (f_.right - f_.left) * w_;
        const double v = (p.y * s - f_.bottom) / (f_.top - f_.bottom) * h_;
        if (!(u >= 0 && u <= w_ && v >= 0 && v <= h_)) return false;
        // The two centres on either side in x and in y; in the outermost
        // half pixel, the last two, extrapolated.
        const int x0 = std::clamp(int(std::floor(u - 0.5)), 0, std::max(w_ - 2, 0));
        const int y0 = std::clamp(int(std::floor(v - 0.5)), 0, std::max(h_ - 2, 0));
        const int x1 = std::min(x0 + 1, w_ - 1), y1 = std::min(y0 + 1, h_ - 1);
        const double tu = x1 > x0 ? u - 0.5 - x0 : 0, tv = y1 > y0 ? v - 0.5 - y0 : 0;
        const double a = z(x0, y0), b = z(x1, y0), c = z(x0, y1), d = z(x1, y1);
        if (std::max(std::max(a, b), std::max(c, d)) - std::min(std::min(a, b), std::min(c, d)) >
            edge_) {
            // Across an edge the interpolation would make a surface up
            // between the near and the far one: the nearest centre's.
            found = tv < 0.5 ? (tu < 0.5 ? a : b) : (tu < 0.5 ? c : d);
            return true;
        }
        // 1 / z is what is linear across the frame on a plane: a plane's
        // depth between centres is its own, not a chord in front of it.
        const double ia = inverse(x0, y0), ib = inverse(x1, y0);
        const double ic = inverse(x0, y1), id = inverse(x1, y1);
        const double low = ia + (ib - ia) * tu;
        const double high = ic + (id - ic) * tu;
        found = 1 / (low + (high - low) * tv);
        return true;
    }
    // The surface's normal at (x, y), facing the eye: from the neighbour in
    // x and in y whose depth is nearer the pixel's, so an edge's pixels
    // take the surface they lie on.
    Vec normal(int x, int y, const Image& frame) const {
        const Vec p = at(x, y);
        auto along = [&](int dx, int dy) -> Vec {
            const int ax = x + dx, ay = y + dy, bx = x - dx, by = y - dy;
            const bool a = ax >= 0 && ay >= 0 && ax < w_ && ay < h_ && !background(ax, ay, frame);
            const bool b = bx >= 0 && by >= 0 && bx < w_ && by < h_ && !background(bx, by, frame);
            if (a && (!b || std::abs(z(ax, ay) - p.z) <= std::abs(z(bx, by) - p.z))) {
                return at(ax, ay) - p;
            }
            if (b) return p - at(bx, by);
            return {};
        };
        Vec n = normalized(cross(along(1, 0), along(0, 1)));
        if (dot(n, n) == 0) return normalized(-1 * p);
        return dot(n, p) > 0 ? -1 * n : n;
    }

private:
    int w_, h_;
    core::PlanFrustum f_;
    double edge_;
    std::vector<double> z_, inverse_;
};

void check(const Image& frame, const core::PlanFrustum& f, const Occlusion& o) {
    if (frame.color_format != ColorFormat::rgba8 || !frame.has_depth()) {
        throw std::invalid_argument("ambient occlusion: expected an rgba8 frame with depth");
    }
    if (!(o.radius > 0) || !std::isfinite(o.radius) || o.kernel_size < 1 || o.kernel_size > 1000 ||
        !(o.bias >= 0) || !std::isfinite(o.bias)) {
        throw std::invalid_argument(
            "ambient occlusion: expected a radius > 0, a kernel of 1 to 1000 samples and a bias "
            ">= 0, got radius " +
            std::to_string(o.radius) + ", " + std::to_string(o.kernel_size) + " samples, bias " +
            std::to_string(o.bias));
    }
    if (!(f.near > 0) || !(f.far > f.near) || !(f.right > f.left) || !(f.top > f.bottom)) {
        throw std::invalid_argument(
            "ambient occlusion: expected a perspective frustum with "
            "0 < near < far, left < right and bottom < top");
    }
}

}  // namespace

void ambient_occlusion(Image& frame, const core::PlanFrustum& frustum, const Occlusion& o,
                       int threads) {
    check(frame, frustum, o);
    const int w = frame.viewport.w, h = frame.viewport.h;
    if (w <= 0 || h <= 0) return;
    const Surface surface(frame, frustum, 4 * o.radius);
    const std::vector<Vec> kernel = hemisphere(o.kernel_size);
    // How far in front of a sample, beyond the bias, a surface occludes it
    // fully: over this a sample's occlusion ramps in.
    const double ramp = o.radius / 10;
    // What of each pixel stays lit, 1 on the background.
    std::vector<float> lit(std::size_t(w) * h, 1.f);
    for_row_bands(h, threads, [&](int first, int end) {
        for (int y = first; y < end; ++y) {
            for (int x = 0; x < w; ++x) {
                if (surface.background(x, y, frame)) continue;
                const Vec p = surface.at(x, y);
                const Vec n = surface.normal(x, y, frame);
                const double angle = turn(x, y);
                const Vec random{std::cos(angle), std::sin(angle), 0};
                Vec tangent = normalized(random - dot(random, n) * n);
                if (dot(tangent, tangent) == 0) tangent = normalized(cross(n, {0, 1, 0}));
                const Vec bitangent = cross(n, tangent);
                double occluded = 0;
                for (const Vec& k : kernel) {
                    const Vec s = p + o.radius * (k.x * tangent + k.y * bitangent + k.z * n);
                    double found = 0;
                    if (!surface.surface_z(s, found)) continue;
                    const double in_front = found - s.z - o.bias;
                    if (in_front <= 0) continue;
                    const double range = smoothstep(o.radius / std::abs(p.z - found));
                    occluded += std::min(in_front / ramp, 1.0) * range;
                }
                lit[std::size_t(y) * w + x] = float(1 - occluded / double(kernel.size()));
            }
        }
    });
    if (o.blur) {
        // VTK's 3x3 weights, the frame's edge clamped.
        const std::vector<float> sharp = lit;
        constexpr std::array<float, 3> weight{0.195346f, 0.123317f, 0.077847f};
        for_row_bands(h, threads, [&](int first, int end) {
            for (int y = first; y < end; ++y) {
                for (int x = 0; x < w; ++x) {
                    float sum = 0;
                    for (int dy = -1; dy <= 1; ++dy) {
                        for (int dx = -1; dx <= 1; ++dx) {
                            const int sx = std::clamp(x + dx, 0, w - 1);
                            const int sy = std::clamp(y + dy, 0, h - 1);
                            sum += weight[std::size_t(std::abs(dx) + std::abs(dy))] *
                                   sharp[std::size_t(sy) * w + sx];
                        }
                    }
                    lit[std::size_t(y) * w + x] = sum;
                }
            }
        });
    }
    for_row_bands(h, threads, [&](int first, int end) {
        for (std::size_t i = std::size_t(first) * w; i < std::size_t(end) * w; ++i) {
            for (std::size_t c = 0; c < 3; ++c) {
                std::uint8_t& v = frame.color[i * 4 + c];
                v = std::uint8_t(std::lround(std::clamp(v * lit[i], 0.f, 255.f)));
            }
        }
    });
    update_roi(frame, threads);
}

}  // namespace tessera::composite
