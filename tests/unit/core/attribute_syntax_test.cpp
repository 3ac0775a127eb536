#include "attribute_syntax.hpp"

#include <gtest/gtest.h>

namespace tessera::core::detail {
namespace {

TEST(AttributeSyntax, ReadsEachKindOfValueInCanonicalForm) {
    const std::vector<Token> tokens =
        tokenize(R"("ssh %h" '"' 0.05 ON [  RED   GREEN ] [ ])", "t.eqc");
    std::size_t pos = 0;
    EXPECT_EQ(read_attribute_value(tokens, pos), "\"ssh %h\"");
    EXPECT_EQ(read_attribute_value(tokens, pos), "'\"'");
    EXPECT_EQ(read_attribute_value(tokens, pos), "0.05");
    EXPECT_EQ(read_attribute_value(tokens, pos), "ON");
    EXPECT_EQ(read_attribute_value(tokens, pos), "[ RED GREEN ]");
    EXPECT_EQ(read_attribute_value(tokens, pos), "[ ]");
    EXPECT_EQ(tokens[pos].kind, Token::Kind::end);
}

TEST(AttributeSyntax, StopsAtTheTokenThatCannotContinueAList) {
    const std::vector<Token> tokens = tokenize(R"([ RED "x" ])", "t.eqc");
    std::size_t pos = 0;
    EXPECT_EQ(read_attribute_value(tokens, pos), std::nullopt);
    EXPECT_EQ(tokens[pos].text, "x");
}

TEST(AttributeSyntax, CanonicalValuesAreAccepted) {
    for (const char* value : {"ON", "\"localhost\"", "'\"'", "-1.5", "[ RED GREEN BLUE ]", "[ ]"})
        EXPECT_TRUE(is_attribute_value(value)) << value;
}

TEST(AttributeSyntax, NonCanonicalOrSeveralValuesAreRefused) {
    for (const char* value : {"", "ON OFF", "[RED]", "\"open", "ON } compound {", "{", "[ \"a\" ]"})
        EXPECT_FALSE(is_attribute_value(value)) << value;
}

}  // namespace
}  // namespace tessera::core::detail
