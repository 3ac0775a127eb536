// A request that cannot be served as it is, and the field of it at fault,
// so that the HTTP answer can name the field ({"field": …}).
#pragma once

#include <stdexcept>
#include <string>

namespace tessera::server {

class FieldError : public std::invalid_argument {
public:
    FieldError(const std::string& message, std::string field)
        : std::invalid_argument(message), field_(std::move(field)) {}
    const std::string& field() const { return field_; }

private:
    std::string field_;
};

}  // namespace tessera::server
