// Integer pixel rectangles, shared by the planner and the compositing
// kernels (which see nothing else of tessera_core).
#pragma once

namespace tessera::core {

// Integer pixels, origin bottom-left as in OpenGL.
struct PixelViewport {
    int x = 0, y = 0, w = 0, h = 0;
    constexpr bool empty() const { return w <= 0 || h <= 0; }
    constexpr long long area() const { return empty() ? 0 : static_cast<long long>(w) * h; }
    friend constexpr bool operator==(const PixelViewport&, const PixelViewport&) = default;
};

}  // namespace tessera::core
