// The unbalanced scene the load equalizer's tests measure against: a model
// filling one corner of the view (or lying at one end of the data), in
// closed form, so that a draw's time is known exactly.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>
#include <vector>

#include "tessera/core/load_equalizer.hpp"

namespace tessera::core::test {

// 90% of the cost in a Gaussian of sigma .1 around one corner of the image
// (or one end of the range), 10% spread evenly, plus a fixed overhead per
// child: the unbalanced scene of a model filling one corner of the view.
struct Scene {
    double sigma = .1;
    double peak = .9;
    double background = .1;
    double overhead = .005;
    bool far_corner = false;  // the peak at (1, 1) instead of (0, 0)

    // The integral of exp(-t^2 / 2 sigma^2) over [a, b], normalized over [0, 1].
    double gauss(double a, double b) const {
        const double s = sigma * std::sqrt(2.0);
        if (far_corner) std::tie(a, b) = std::pair{1 - b, 1 - a};
        return (std::erf(b / s) - std::erf(a / s)) / std::erf(1 / s);
    }
    double cost(const Viewport& v) const {
        return background * v.w * v.h + peak * gauss(v.x, v.x + v.w) * gauss(v.y, v.y + v.h);
    }
    double cost(const Range& r) const {
        return background * (r.end - r.start) + peak * gauss(r.start, r.end);
    }
    double time(const Viewport& v) const { return overhead + cost(v); }
    double time(const Range& r) const { return overhead + cost(r); }
    // A task that draws part of the image and part of the data: the image's
    // and the data's cost are independent, so their shares multiply.
    double time(const Viewport& v, const Range& r) const { return overhead + cost(v) * cost(r); }
};

// The slowest over the fastest child's time.
inline double imbalance(const std::vector<LoadSample>& samples) {
    double slowest = 0;
    double fastest = std::numeric_limits<double>::infinity();
    for (const LoadSample& s : samples) {
        slowest = std::max(slowest, s.time);
        fastest = std::min(fastest, s.time);
    }
    return slowest / fastest;
}

}  // namespace tessera::core::test
