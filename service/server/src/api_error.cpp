#include "tessera/server/api_error.hpp"

#include <nlohmann/json.hpp>

namespace tessera::server {

std::string_view code_name(ApiCode code) {
    switch (code) {
        case ApiCode::invalid_argument:
            return "invalid_argument";
        case ApiCode::failed_precondition:
            return "failed_precondition";
        case ApiCode::unauthenticated:
            return "unauthenticated";
        case ApiCode::permission_denied:
            return "permission_denied";
        case ApiCode::not_found:
            return "not_found";
        case ApiCode::already_exists:
            return "already_exists";
        case ApiCode::aborted:
            return "aborted";
        case ApiCode::resource_exhausted:
            return "resource_exhausted";
        case ApiCode::deadline_exceeded:
            return "deadline_exceeded";
        case ApiCode::unimplemented:
            return "unimplemented";
        case ApiCode::unavailable:
            return "unavailable";
        case ApiCode::internal:
            return "internal";
    }
    return "internal";
}

// gRPC's status codes (grpc/status.h).
int grpc_number(ApiCode code) {
    switch (code) {
        case ApiCode::invalid_argument:
            return 3;
        case ApiCode::deadline_exceeded:
            return 4;
        case ApiCode::not_found:
            return 5;
        case ApiCode::already_exists:
            return 6;
        case ApiCode::permission_denied:
            return 7;
        case ApiCode::resource_exhausted:
            return 8;
        case ApiCode::failed_precondition:
            return 9;
        case ApiCode::aborted:
            return 10;
        case ApiCode::unimplemented:
            return 12;
        case ApiCode::internal:
            return 13;
        case ApiCode::unavailable:
            return 14;
        case ApiCode::unauthenticated:
            return 16;
    }
    return 13;
}

// The Connect protocol's table of codes to HTTP statuses.
int http_status(ApiCode code) {
    switch (code) {
        case ApiCode::invalid_argument:
        case ApiCode::failed_precondition:
            return 400;
        case ApiCode::unauthenticated:
            return 401;
        case ApiCode::permission_denied:
            return 403;
        case ApiCode::not_found:
            return 404;
        case ApiCode::already_exists:
        case ApiCode::aborted:
            return 409;
        case ApiCode::resource_exhausted:
            return 429;
        case ApiCode::deadline_exceeded:
            return 504;
        case ApiCode::unimplemented:
            return 501;
        case ApiCode::unavailable:
            return 503;
        case ApiCode::internal:
            return 500;
    }
    return 500;
}

ApiError::ApiError(ApiCode code, const std::string& message, std::string field)
    : std::runtime_error(message),
      code_(code),
      status_(http_status(code)),
      field_(std::move(field)) {}

ApiError::ApiError(ApiCode code, int status, const std::string& message)
    : std::runtime_error(message), code_(code), status_(status) {}

ApiError from_refusal(const tessera::v1::Refused& refused) {
    namespace v1 = tessera::v1;
    const std::string& field = refused.field();
    switch (refused.code()) {
        case v1::REFUSAL_CODE_NOT_FOUND:
            return {ApiCode::not_found, refused.reason(), field};
        case v1::REFUSAL_CODE_PIPES_BUSY:
        case v1::REFUSAL_CODE_CONFLICT:
            return {ApiCode::aborted, refused.reason(), field};
        case v1::REFUSAL_CODE_ALREADY_EXISTS:
            return {ApiCode::already_exists, refused.reason(), field};
        case v1::REFUSAL_CODE_RESOURCE_EXHAUSTED:
            return {ApiCode::resource_exhausted, refused.reason(), field};
        case v1::REFUSAL_CODE_UNAVAILABLE:
            return {ApiCode::unavailable, refused.reason(), field};
        case v1::REFUSAL_CODE_SESSION_ENDED:
            return {ApiCode::failed_precondition, refused.reason(), field};
        case v1::REFUSAL_CODE_NO_FRAME_YET:
            return {ApiCode::deadline_exceeded, refused.reason(), field};
        case v1::REFUSAL_CODE_INVALID_REQUEST:
            return {ApiCode::invalid_argument, refused.reason(), field};
        case v1::REFUSAL_CODE_UNAUTHENTICATED:
            return {ApiCode::unauthenticated, refused.reason(), field};
        case v1::REFUSAL_CODE_PERMISSION_DENIED:
            return {ApiCode::permission_denied, refused.reason(), field};
        default:
            // Registration refusals answer agents, never an API call.
            return {ApiCode::internal, "control server refused: " + refused.reason()};
    }
}

ErrorResponse to_error_response(const ApiError& error) {
    nlohmann::json body{{"code", code_name(error.code())}, {"message", error.what()}};
    if (!error.field().empty()) body["field"] = error.field();
    // Messages quote what came, which may be any bytes; replaced, not thrown.
    return {error.status(), body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)};
}

ApiError api_error_of(std::exception_ptr error) {
    try {
        std::rethrow_exception(error);
    } catch (const ApiError& e) {
        return e;
    } catch (const std::invalid_argument& e) {
        return {ApiCode::invalid_argument, e.what()};
    } catch (const std::exception& e) {
        return {ApiCode::internal, e.what()};
    } catch (...) {
        return {ApiCode::internal, "unknown error"};
    }
}

ErrorResponse to_error_response(std::exception_ptr error) {
    return to_error_response(api_error_of(error));
}

}  // namespace tessera::server
