// The viewer's mouse as camera motions: SetCamera's deltas (azimuth and
// elevation in degrees, zoom a factor), gathered between messages so that
// a fast drag sends one message per displayed frame, not one per event.
// The scales are the web page's, so that both feel the same.
#pragma once

#include <string>

namespace tessera::cli {

struct CameraDelta {
    double azimuth = 0;
    double elevation = 0;
    double zoom = 1;

    bool empty() const { return azimuth == 0 && elevation == 0 && zoom == 1; }
    // Angles add, zoom factors multiply.
    CameraDelta& operator+=(const CameraDelta& other);
};

// A left-button drag by (dx, dy) pixels, y down as the window reports it,
// over an image shown `width` x `height` pixels large: across the whole
// image turns 200 degrees, as VTK's trackball camera.
CameraDelta drag_delta(double dx, double dy, double width, double height);

// Wheel notches, positive away from the user: each moves 10 % closer.
CameraDelta wheel_delta(double notches);

// {"camera": {...}} with the fields that move; throws std::invalid_argument
// for an empty delta, which no message should carry.
std::string camera_message(const CameraDelta& delta);

}  // namespace tessera::cli
