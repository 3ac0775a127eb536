#include "lexer.hpp"

#include <gtest/gtest.h>

#include "tessera/core/config_error.hpp"

namespace tessera::core::detail {
namespace {

using Kind = Token::Kind;

std::vector<Kind> kinds(const std::vector<Token>& tokens) {
    std::vector<Kind> out;
    for (const Token& t : tokens) out.push_back(t.kind);
    return out;
}

std::string error_of(std::string_view text) {
    try {
        tokenize(text, "t.eqc");
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "no error";
}

TEST(Lexer, SplitsPunctuationWordsStringsAndNumbers) {
    const auto tokens = tokenize("channel { name \"c1\" viewport [ 0 .5 ] } ( )", "t.eqc");
    EXPECT_EQ(
        kinds(tokens),
        (std::vector<Kind>{Kind::word, Kind::open_brace, Kind::word, Kind::string, Kind::word,
                           Kind::open_bracket, Kind::number, Kind::number, Kind::close_bracket,
                           Kind::close_brace, Kind::open_paren, Kind::close_paren, Kind::end}));
    EXPECT_EQ(tokens[3].text, "c1");
}

TEST(Lexer, ReadsEveryNumberFormTheCorpusUses) {
    const auto tokens = tokenize(".5 -1.6 1e-3 +2 1. 1.f 3.5E2 -.25", "t.eqc");
    const std::vector<double> expected = {.5, -1.6, 1e-3, 2, 1, 1, 350, -.25};
    ASSERT_EQ(tokens.size(), expected.size() + 1);
    for (std::size_t i = 0; i < expected.size(); ++i) {
        EXPECT_EQ(tokens[i].kind, Kind::number) << tokens[i].text;
        EXPECT_EQ(tokens[i].number, expected[i]) << tokens[i].text;
    }
}

TEST(Lexer, DigitsFollowedByLettersAreAWordLikeTheMode2D) {
    const auto tokens = tokenize("mode 2D", "t.eqc");
    EXPECT_EQ(tokens[1].kind, Kind::word);
    EXPECT_EQ(tokens[1].text, "2D");
}

TEST(Lexer, DropsHashAndSlashCommentsButKeepsTheHeader) {
    const auto tokens = tokenize("#Equalizer 1.1 ascii\n# a comment\n// another\nserver", "t.eqc");
    ASSERT_EQ(tokens.size(), 5u);
    EXPECT_EQ(tokens[0].kind, Kind::header);
    EXPECT_EQ(tokens[1].text, "1.1");
    EXPECT_EQ(tokens[3].text, "server");
    EXPECT_EQ(tokens[3].line, 4);
}

TEST(Lexer, CountsLinesAndColumnsFromOne) {
    const auto tokens = tokenize("a\n  b\tc", "t.eqc");
    EXPECT_EQ(tokens[1].line, 2);
    EXPECT_EQ(tokens[1].column, 3);
    EXPECT_EQ(tokens[2].column, 5);
}

TEST(Lexer, ReadsCharacterLiteralsAndEscapedQuotes) {
    const auto tokens = tokenize(R"('"' "say \"hi\"")", "t.eqc");
    EXPECT_EQ(tokens[0].kind, Kind::character);
    EXPECT_EQ(tokens[0].text, "\"");
    EXPECT_EQ(tokens[1].text, "say \"hi\"");
}

TEST(Lexer, UnterminatedStringNamesWhereItStarted) {
    EXPECT_EQ(error_of("name\n  \"open"), "t.eqc:2:3: unterminated string");
}

TEST(Lexer, StringsMustBeUtf8) {
    EXPECT_EQ(tokenize("\"gr\xc3\xbcn\"", "t.eqc")[0].text, "gr\xc3\xbcn");
    EXPECT_EQ(error_of("name \"a\xe1\x28" "b\""), "t.eqc:1:6: string is not valid UTF-8");
    EXPECT_EQ(error_of("\"\xc0\xaf\""), "t.eqc:1:1: string is not valid UTF-8");
    EXPECT_EQ(error_of("\"\xed\xa0\x80\""), "t.eqc:1:1: string is not valid UTF-8");
    EXPECT_EQ(error_of("\"\xf0\x9f\x98\""), "t.eqc:1:1: string is not valid UTF-8");
}

TEST(Lexer, UnknownCharacterIsAnError) {
    EXPECT_EQ(error_of("compound ;"), "t.eqc:1:10: unexpected character ';'");
}

TEST(Lexer, UnprintableCharacterIsShownInHex) {
    EXPECT_EQ(error_of("a \x01"), "t.eqc:1:3: unexpected character '\\x01'");
    EXPECT_EQ(error_of("\xff"), "t.eqc:1:1: unexpected character '\\xff'");
}

TEST(Lexer, SignedWordIsAMalformedNumber) {
    EXPECT_EQ(error_of("-2D"), "t.eqc:1:1: malformed number \"-2D\"");
}

TEST(Lexer, DescribesTokensForMessages) {
    const auto tokens = tokenize("word \"s\" 12", "t.eqc");
    EXPECT_EQ(describe(tokens[0]), "\"word\"");
    EXPECT_EQ(describe(tokens[1]), "string \"s\"");
    EXPECT_EQ(describe(tokens[2]), "number 12");
    EXPECT_EQ(describe(tokens[3]), "end of file");
}

}  // namespace
}  // namespace tessera::core::detail
