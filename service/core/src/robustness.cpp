#include "tessera/core/robustness.hpp"

#include "tessera/core/config_error.hpp"

namespace tessera::core {

Robustness robustness(const Config& config) {
    Robustness out = Robustness::on;
    for (const Attribute& a : config.attributes) {
        if (a.name != "robustness") continue;
        if (a.value == "OFF") {
            out = Robustness::off;
        } else if (a.value == "ON" || a.value == "AUTO") {
            out = Robustness::on;
        } else {
            throw ConfigError(a.where, "robustness " + a.value + ": expected ON, OFF or AUTO");
        }
    }
    return out;
}

}  // namespace tessera::core
