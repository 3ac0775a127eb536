// The public API's errors: a gRPC code name, the HTTP status it maps to,
// a message and, for bad input, the request field at fault. Handlers throw
// ApiError (or anything else); to_error_response is the one place where an
// exception becomes a status and a JSON body.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include "tessera/v1/agent.pb.h"

namespace tessera::server {

enum class ApiCode {
    invalid_argument,
    failed_precondition,
    unauthenticated,
    permission_denied,
    not_found,
    already_exists,
    aborted,
    resource_exhausted,
    deadline_exceeded,
    unimplemented,
    unavailable,
    internal,
};

// "invalid_argument", as the body's `code` says it.
std::string_view code_name(ApiCode code);
// gRPC's number of a code (invalid_argument 3, not_found 5, ...), as
// gRPC's status and gRPC-Web's grpc-status say it.
int grpc_number(ApiCode code);
// The HTTP status a code answers with (invalid_argument 400, not_found 404,
// aborted 409, ...).
int http_status(ApiCode code);

class ApiError : public std::runtime_error {
public:
    ApiError(ApiCode code, const std::string& message, std::string field = {});
    // An error whose HTTP status is not its code's: 405 for a path served
    // under another method.
    ApiError(ApiCode code, int status, const std::string& message);

    ApiCode code() const { return code_; }
    int status() const { return status_; }
    const std::string& field() const { return field_; }

private:
    ApiCode code_;
    int status_;
    std::string field_;
};

// The control server's refusal as the API error it means.
ApiError from_refusal(const tessera::v1::Refused& refused);

struct ErrorResponse {
    int status = 500;
    std::string body;  // {"code":"…","field":"…","message":"…"}; no field when none
};

// An exception as the API error it means: an ApiError as it says,
// std::invalid_argument as invalid_argument, anything else as internal.
ApiError api_error_of(std::exception_ptr error);

// An exception as a response, its error as api_error_of says.
ErrorResponse to_error_response(std::exception_ptr error);
ErrorResponse to_error_response(const ApiError& error);

}  // namespace tessera::server
