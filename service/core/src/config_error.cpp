#include "tessera/core/config_error.hpp"

#include <utility>

namespace tessera::core {

namespace {

std::string located(const SourceLocation& where, const std::string& message) {
    if (where.line == 0) return where.file.empty() ? message : where.file + ": " + message;
    return where.file + ":" + std::to_string(where.line) + ":" + std::to_string(where.column) +
           ": " + message;
}

}  // namespace

ConfigError::ConfigError(SourceLocation where, std::string message)
    : std::runtime_error(located(where, message)),
      where_(std::move(where)),
      message_(std::move(message)) {}

UnsupportedError::UnsupportedError(SourceLocation where, std::string attribute)
    : ConfigError(std::move(where), "unsupported: " + attribute), attribute_(std::move(attribute)) {}

}  // namespace tessera::core
