// The data range each channel's pixels hold, per eye, while a frame is
// planned: its last draw, and the slabs blended into it since; none after
// a clear. An alpha assemble sorts the held slab among the slabs it
// receives, so that the channel's own pixels keep their back-to-front
// place (routing.hpp's order_inputs).
#pragma once

#include <map>
#include <utility>
#include <vector>

#include "tessera/core/routing.hpp"

namespace tessera::core {

class HeldSlabs {
public:
    void cleared(int channel, Eye eye);
    void drew(int channel, Eye eye, const Range& range);

    // The inputs of an assemble on `channel`, ordered with the held slab
    // among them; the channel then holds the slabs it blends as well.
    std::vector<FrameInput> assemble(int channel, Eye eye, std::vector<RoutedInput> inputs,
                                     const DataLayout& data, const Vec3& viewer);

private:
    std::map<std::pair<int, Eye>, Range> held_;
};

}  // namespace tessera::core
