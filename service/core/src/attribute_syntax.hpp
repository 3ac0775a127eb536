// The grammar of attribute settings, shared by the text parser and the
// JSON reader so that both accept the same names and the same values.
#pragma once

#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "lexer.hpp"

namespace tessera::core::detail {

using Keywords = std::initializer_list<std::string_view>;

// The names each block accepts as `name value` settings: `global { }`,
// the `attributes { }` of config, node, pipe, window, channel, view and
// compound, and the settings of `connection { }` and `observer { }`.
namespace attribute_names {
extern const Keywords global_attributes;
extern const Keywords config_attributes;
extern const Keywords node_attributes;
extern const Keywords pipe_attributes;
extern const Keywords window_attributes;
extern const Keywords channel_attributes;
extern const Keywords view_attributes;
extern const Keywords compound_attributes;
extern const Keywords connection_attributes;
extern const Keywords observer_attributes;
// Settings of equalizer blocks kept as attributes (the rest are fields).
extern const Keywords load_equalizer_attributes;
extern const Keywords tile_equalizer_attributes;
}  // namespace attribute_names

// Reads one value at tokens[pos]: a string, a character, a number, a word
// or a bracketed list of words and numbers. Returns its canonical text (what
// the printer writes back) and moves pos past it; nullopt leaves pos at the
// token that cannot start or continue a value.
std::optional<std::string> read_attribute_value(const std::vector<Token>& tokens, std::size_t& pos);

// True when text is exactly one value in canonical form, as parsing stores
// it: printing it and reading it back gives text again.
bool is_attribute_value(std::string_view text);

}  // namespace tessera::core::detail
