// What the config language can say and the planner cannot plan yet: pixel
// and subpixel decompositions, zoom, equalizers other than the load, tree
// and framerate equalizers. Refused by
// place, so a user sees which line the planner cannot honour.
#pragma once

#include "tessera/core/config.hpp"

namespace tessera::core {

// Throws UnsupportedError for the first such attribute in `compound` or
// below it.
void refuse_unsupported(const Compound& compound);

}  // namespace tessera::core
