// The one error type of the config language: a place and a message naming
// the fault. what() is "file:line:col: message", the form compilers use, so
// editors can jump to it.
#pragma once

#include <stdexcept>
#include <string>

#include "tessera/core/config.hpp"

namespace tessera::core {

class ConfigError : public std::runtime_error {
public:
    ConfigError(SourceLocation where, std::string message);

    const SourceLocation& where() const { return where_; }
    const std::string& message() const { return message_; }

private:
    SourceLocation where_;
    std::string message_;
};

// The planner's refusal of something it parses but cannot plan yet; what()
// is "file:line:col: unsupported: <attribute>".
class UnsupportedError : public ConfigError {
public:
    UnsupportedError(SourceLocation where, std::string attribute);
    const std::string& attribute() const { return attribute_; }

private:
    std::string attribute_;
};

}  // namespace tessera::core
