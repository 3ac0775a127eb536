#include "lexer.hpp"

#include <cctype>
#include <charconv>

#include "tessera/core/config_error.hpp"

namespace tessera::core::detail {

namespace {

// The JSON form, like protobuf strings, carries text only as UTF-8.
bool is_utf8(std::string_view text) {
    std::size_t i = 0;
    while (i < text.size()) {
        const auto c = static_cast<unsigned char>(text[i]);
        std::size_t extra = 0;
        unsigned min = 0;
        if (c < 0x80) {
            ++i;
            continue;
        } else if ((c & 0xe0) == 0xc0) {
            extra = 1;
            min = 0x80;
        } else if ((c & 0xf0) == 0xe0) {
            extra = 2;
            min = 0x800;
        } else if ((c & 0xf8) == 0xf0) {
            extra = 3;
            min = 0x10000;
        } else {
            return false;
        }
        if (i + extra >= text.size()) return false;
        unsigned code = c & (0x3fu >> extra);
        for (std::size_t k = 1; k <= extra; ++k) {
            const auto next = static_cast<unsigned char>(text[i + k]);
            if ((next & 0xc0) != 0x80) return false;
            code = (code << 6) | (next & 0x3fu);
        }
        if (code < min || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) return false;
        i += extra + 1;
    }
    return true;
}

bool is_word_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
bool is_digit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

class Lexer {
public:
    Lexer(std::string_view text, std::string_view file_name) : text_(text), file_(file_name) {}

    std::vector<Token> run() {
        std::vector<Token> tokens;
        for (;;) {
            skip_blanks_and_comments();
            Token token;
            token.line = line_;
            token.column = column_;
            if (at_end()) {
                tokens.push_back(token);
                return tokens;
            }
            const char c = peek();
            if (starts_header()) {
                advance(header_.size());
                token.kind = Token::Kind::header;
                token.text = header_;
            } else if (c == '"') {
                token.kind = Token::Kind::string;
                token.text = quoted('"', token);
            } else if (c == '\'') {
                token.kind = Token::Kind::character;
                token.text = quoted('\'', token);
                if (token.text.size() != 1)
                    fail(token,
                         "a character literal holds one character, got '" + token.text + "'");
            } else if (starts_number()) {
                number(token);
            } else if (is_word_char(c)) {
                token.kind = Token::Kind::word;
                while (!at_end() && is_word_char(peek())) token.text += take();
            } else {
                token.kind = punctuation(c);
                token.text = std::string(1, take());
            }
            tokens.push_back(std::move(token));
        }
    }

private:
    static constexpr std::string_view header_ = "#Equalizer";

    bool at_end() const { return pos_ >= text_.size(); }
    char peek(std::size_t ahead = 0) const {
        return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0';
    }
    char take() {
        const char c = text_[pos_++];
        if (c == '\n') {
            ++line_;
            column_ = 1;
        } else {
            ++column_;
        }
        return c;
    }
    void advance(std::size_t n) {
        for (std::size_t i = 0; i < n; ++i) take();
    }

    [[noreturn]] void fail(const Token& at, const std::string& message) const {
        throw ConfigError(SourceLocation{std::string(file_), at.line, at.column}, message);
    }

    bool starts_header() const {
        return text_.substr(pos_, header_.size()) == header_ && !is_word_char(peek(header_.size()));
    }

    void skip_blanks_and_comments() {
        while (!at_end()) {
            const char c = peek();
            if (std::isspace(static_cast<unsigned char>(c))) {
                take();
            } else if ((c == '#' && !starts_header()) || (c == '/' && peek(1) == '/')) {
                while (!at_end() && peek() != '\n') take();
            } else {
                return;
            }
        }
    }

    bool starts_number() const {
        std::size_t i = 0;
        if (peek() == '+' || peek() == '-') i = 1;
        if (is_digit(peek(i))) return true;
        return peek(i) == '.' && is_digit(peek(i + 1));
    }

    // Equalizer's grammar has keywords that start with a digit (`mode 2D`),
    // so digits followed by letters make a word, except C's float suffix
    // (`damping 1.f`), which some configs carry.
    void number(Token& token) {
        const std::size_t start = pos_;
        const bool signed_start = peek() == '+' || peek() == '-';
        if (signed_start) take();
        while (is_digit(peek())) take();
        if (peek() == '.') {
            take();
            while (is_digit(peek())) take();
        }
        if ((peek() == 'e' || peek() == 'E') &&
            (is_digit(peek(1)) || ((peek(1) == '-' || peek(1) == '+') && is_digit(peek(2))))) {
            take();
            take();
            while (is_digit(peek())) take();
        }
        std::string_view digits = text_.substr(start, pos_ - start);
        if ((peek() == 'f' || peek() == 'F') && !is_word_char(peek(1))) {
            take();
        } else if (is_word_char(peek())) {
            if (signed_start) {
                while (is_word_char(peek())) take();
                token.text = std::string(text_.substr(start, pos_ - start));
                fail(token, "malformed number \"" + token.text + "\"");
            }
            token.kind = Token::Kind::word;
            while (is_word_char(peek())) take();
            token.text = std::string(text_.substr(start, pos_ - start));
            return;
        }
        token.kind = Token::Kind::number;
        token.text = std::string(text_.substr(start, pos_ - start));
        if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
        const auto [end, error] =
            std::from_chars(digits.data(), digits.data() + digits.size(), token.number);
        if (error != std::errc() || end != digits.data() + digits.size())
            fail(token, "malformed number \"" + token.text + "\"");
    }

    std::string quoted(char quote, const Token& token) {
        take();
        std::string value;
        for (;;) {
            if (at_end() || peek() == '\n')
                fail(token, std::string("unterminated ") +
                                (quote == '"' ? "string" : "character literal"));
            const char c = take();
            if (c == quote) {
                if (!is_utf8(value))
                    fail(token, std::string(quote == '"' ? "string" : "character literal") +
                                    " is not valid UTF-8");
                return value;
            }
            // Escapes let a printed name carry quotes and backslashes.
            if (c == '\\' && (peek() == quote || peek() == '\\')) {
                value += take();
            } else {
                value += c;
            }
        }
    }

    Token::Kind punctuation(char c) {
        switch (c) {
            case '{':
                return Token::Kind::open_brace;
            case '}':
                return Token::Kind::close_brace;
            case '[':
                return Token::Kind::open_bracket;
            case ']':
                return Token::Kind::close_bracket;
            case '(':
                return Token::Kind::open_paren;
            case ')':
                return Token::Kind::close_paren;
            default:
                break;
        }
        Token at;
        at.line = line_;
        at.column = column_;
        static constexpr char hex[] = "0123456789abcdef";
        const auto byte = static_cast<unsigned char>(c);
        const std::string shown = std::isprint(byte)
                                      ? std::string(1, c)
                                      : std::string("\\x") + hex[byte >> 4] + hex[byte & 0xf];
        fail(at, "unexpected character '" + shown + "'");
    }

    std::string_view text_;
    std::string_view file_;
    std::size_t pos_ = 0;
    int line_ = 1;
    int column_ = 1;
};

}  // namespace

std::string describe(const Token& token) {
    switch (token.kind) {
        case Token::Kind::end:
            return "end of file";
        case Token::Kind::string:
            return "string \"" + token.text + "\"";
        case Token::Kind::character:
            return "character '" + token.text + "'";
        case Token::Kind::number:
            return "number " + token.text;
        default:
            return "\"" + token.text + "\"";
    }
}

std::vector<Token> tokenize(std::string_view text, std::string_view file_name) {
    return Lexer(text, file_name).run();
}

}  // namespace tessera::core::detail
