// Tokens of the `.eqc` text form. Private to the parser and its tests.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "tessera/core/config.hpp"

namespace tessera::core::detail {

struct Token {
    enum class Kind {
        word,       // keywords and bare values: compound, COLOR, 2D, relative_to_observer
        string,     // "text", without the quotes
        character,  // 'c', without the quotes
        number,     // 12, -1.6, .5, 1e-3, 1.f
        header,     // #Equalizer, the start of the 1.x file header
        open_brace,
        close_brace,
        open_bracket,
        close_bracket,
        open_paren,
        close_paren,
        end,
    };
    Kind kind = Kind::end;
    std::string text;  // the token as written, except strings and characters (unquoted)
    double number = 0;
    int line = 1;
    int column = 1;
};

// What a token is, for messages: `"compund"`, `number 12`, `end of file`.
std::string describe(const Token& token);

// Splits text into tokens; comments (`#` and `//` to end of line) are
// dropped. Throws ConfigError at the first character no token starts with.
std::vector<Token> tokenize(std::string_view text, std::string_view file_name);

}  // namespace tessera::core::detail
