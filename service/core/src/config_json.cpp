#include "tessera/core/config_json.hpp"

#include <google/protobuf/util/json_util.h>

#include <stdexcept>
#include <string>

#include "tessera/core/config_error.hpp"
#include "tessera/core/json_limits.hpp"

namespace tessera::core {

std::string to_json(const ConfigFile& file) {
    google::protobuf::util::JsonPrintOptions options;
    options.preserve_proto_field_names = true;
    std::string json;
    const auto status = google::protobuf::util::MessageToJsonString(to_proto(file), &json, options);
    if (!status.ok())
        throw ConfigError(SourceLocation{}, "cannot write JSON: " + std::string(status.message()));
    return json;
}

ConfigFile config_from_json(std::string_view json) {
    try {
        check_json_depth(json, max_json_depth, "config JSON");
    } catch (const std::invalid_argument& e) {
        throw ConfigError(SourceLocation{}, e.what());
    }
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = false;
    v1::ConfigFile message;
    const auto status = google::protobuf::util::JsonStringToMessage(
        google::protobuf::StringPiece(json.data(), json.size()), &message, options);
    if (!status.ok())
        throw ConfigError(SourceLocation{},
                          "invalid config JSON: " + std::string(status.message()));
    return from_proto(message);
}

}  // namespace tessera::core
