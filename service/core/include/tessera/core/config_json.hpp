// The JSON form of a config: the protobuf message tessera.v1.ConfigFile
// (api/tessera/v1/config.proto) and its protobuf JSON mapping, with the
// proto field names (snake_case) as keys.
#pragma once

#include <string>
#include <string_view>

#include "tessera/core/config.hpp"
#include "tessera/v1/config.pb.h"

namespace tessera::core {

v1::ConfigFile to_proto(const ConfigFile& file);

// Throws ConfigError naming the field path ("configs[0].compounds[1].tasks")
// where a message holds something the model cannot: an unspecified enum, a
// missing wall corner. Elements of the result remember their field path as
// their `where`, so validation messages name it too.
ConfigFile from_proto(const v1::ConfigFile& message);

std::string to_json(const ConfigFile& file);

// Unknown fields are rejected. Throws ConfigError naming the field path.
ConfigFile config_from_json(std::string_view json);

}  // namespace tessera::core
