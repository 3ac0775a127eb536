#include "tessera/server/api_error.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tessera::server {
namespace {

namespace v1 = tessera::v1;

TEST(ApiError, CodesAnswerWithTheConnectProtocolsStatuses) {
    const std::vector<std::tuple<ApiCode, std::string, int>> table{
        {ApiCode::invalid_argument, "invalid_argument", 400},
        {ApiCode::failed_precondition, "failed_precondition", 400},
        {ApiCode::unauthenticated, "unauthenticated", 401},
        {ApiCode::permission_denied, "permission_denied", 403},
        {ApiCode::not_found, "not_found", 404},
        {ApiCode::already_exists, "already_exists", 409},
        {ApiCode::aborted, "aborted", 409},
        {ApiCode::resource_exhausted, "resource_exhausted", 429},
        {ApiCode::deadline_exceeded, "deadline_exceeded", 504},
        {ApiCode::unimplemented, "unimplemented", 501},
        {ApiCode::unavailable, "unavailable", 503},
        {ApiCode::internal, "internal", 500},
    };
    for (const auto& [code, name, status] : table) {
        EXPECT_EQ(code_name(code), name);
        EXPECT_EQ(http_status(code), status) << name;
    }
}

TEST(ApiError, BodyNamesTheFieldWhenThereIsOne) {
    const auto with =
        to_error_response(ApiError(ApiCode::invalid_argument, "width: expected a number", "width"));
    EXPECT_EQ(with.status, 400);
    EXPECT_EQ(
        with.body,
        R"({"code":"invalid_argument","field":"width","message":"width: expected a number"})");
    const auto without = to_error_response(ApiError(ApiCode::not_found, "no session 's9'"));
    EXPECT_EQ(without.status, 404);
    EXPECT_EQ(without.body, R"({"code":"not_found","message":"no session 's9'"})");
}

TEST(ApiError, AStatusApartFromTheCodesKeepsTheCode) {
    const ApiError error(ApiCode::unimplemented, 405, "PUT /v1/nodes: expected GET");
    EXPECT_EQ(error.status(), 405);
    EXPECT_EQ(to_error_response(error).body,
              R"({"code":"unimplemented","message":"PUT /v1/nodes: expected GET"})");
}

TEST(ApiError, ExceptionsBecomeErrorsInOnePlace) {
    auto of = [](auto thrown) {
        try {
            throw thrown;
        } catch (...) {
            return to_error_response(std::current_exception());
        }
    };
    EXPECT_EQ(of(ApiError(ApiCode::aborted, "pipes busy")).status, 409);
    const auto invalid = of(std::invalid_argument("zoom 0: expected a positive factor"));
    EXPECT_EQ(invalid.status, 400);
    EXPECT_EQ(invalid.body,
              R"({"code":"invalid_argument","message":"zoom 0: expected a positive factor"})");
    const auto other = of(std::runtime_error("disk full"));
    EXPECT_EQ(other.status, 500);
    EXPECT_EQ(other.body, R"({"code":"internal","message":"disk full"})");
    EXPECT_EQ(of(42).body, R"({"code":"internal","message":"unknown error"})");
}

TEST(ApiError, BytesThatAreNoUtf8InAMessageAreReplaced) {
    const auto response = to_error_response(ApiError(ApiCode::invalid_argument, "got \xff"));
    EXPECT_EQ(response.body, "{\"code\":\"invalid_argument\",\"message\":\"got \xEF\xBF\xBD\"}");
}

TEST(ApiError, RefusalsMapToTheCodeTheyMean) {
    auto code_of = [](v1::RefusalCode code) {
        v1::Refused refused;
        refused.set_code(code);
        refused.set_reason("why");
        return from_refusal(refused).code();
    };
    EXPECT_EQ(code_of(v1::REFUSAL_CODE_NOT_FOUND), ApiCode::not_found);
    EXPECT_EQ(code_of(v1::REFUSAL_CODE_PIPES_BUSY), ApiCode::aborted);
    EXPECT_EQ(code_of(v1::REFUSAL_CODE_SESSION_ENDED), ApiCode::failed_precondition);
    EXPECT_EQ(code_of(v1::REFUSAL_CODE_NO_FRAME_YET), ApiCode::deadline_exceeded);
    EXPECT_EQ(code_of(v1::REFUSAL_CODE_INVALID_REQUEST), ApiCode::invalid_argument);
    EXPECT_EQ(code_of(v1::REFUSAL_CODE_NAME_TAKEN), ApiCode::internal);
    v1::Refused refused;
    refused.set_code(v1::REFUSAL_CODE_NOT_FOUND);
    refused.set_reason("no session 's3'");
    EXPECT_STREQ(from_refusal(refused).what(), "no session 's3'");
}

}  // namespace
}  // namespace tessera::server
