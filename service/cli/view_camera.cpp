#include "view_camera.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace tessera::cli {
namespace {

constexpr double degrees_across = 200;
constexpr double zoom_per_notch = 1.1;

}  // namespace

CameraDelta& CameraDelta::operator+=(const CameraDelta& other) {
    azimuth += other.azimuth;
    elevation += other.elevation;
    zoom *= other.zoom;
    return *this;
}

CameraDelta drag_delta(double dx, double dy, double width, double height) {
    if (!(width > 0) || !(height > 0)) return {};
    // Dragging right turns the camera left about the focal point, so the
    // scene follows the pointer.
    return {-dx * degrees_across / width, dy * degrees_across / height, 1};
}

CameraDelta wheel_delta(double notches) { return {0, 0, std::pow(zoom_per_notch, notches)}; }

std::string camera_message(const CameraDelta& delta) {
    if (delta.empty()) throw std::invalid_argument("camera_message: the delta moves nothing");
    nlohmann::json camera = nlohmann::json::object();
    if (delta.azimuth != 0) camera["azimuth"] = delta.azimuth;
    if (delta.elevation != 0) camera["elevation"] = delta.elevation;
    if (delta.zoom != 1) camera["zoom"] = delta.zoom;
    return nlohmann::json{{"camera", camera}}.dump();
}

}  // namespace tessera::cli
