// Whitespace-separated tokens with '#' comments and line numbers, for the text formats
// (.lid, the .lif header, parameters.cfg values). Internal to slf_converters.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "converters/lightpack.h"
#include "format/core/status.h"

namespace slf {

struct Token {
  std::string text;
  int line = 0;
};

class TokenStream {
 public:
  TokenStream(std::string_view text, std::string file_name);

  bool done() const { return pos_ >= tokens_.size(); }
  const Token& next() { return tokens_[pos_++]; }
  const Token* peek() const { return done() ? nullptr : &tokens_[pos_]; }
  // "'<file>' line <n>: "
  std::string where(int line) const;

  // The next token as a number / integer in [lo, hi] / word on line `line`; errors read
  // "'<file>' line <n>: <field>: <what>, got \"<token>\"".
  StatusOr<double> number(int line, const std::string& field, const std::string& what);
  StatusOr<int64_t> integer(int line, const std::string& field, const std::string& what, int64_t lo, int64_t hi);
  StatusOr<std::string> word(int line, const std::string& field, const std::string& what);
  // Two integers in [lo, hi] on line `line`: "expected 2 positive integers, got \"4 -1\"".
  StatusOr<std::pair<int64_t, int64_t>> integer_pair(int line, const std::string& field, int64_t lo, int64_t hi);

 private:
  std::string got(int line) const;
  std::vector<Token> tokens_;
  size_t pos_ = 0;
  std::string file_;
};

// The 24 numbers of a quad (4 corners x y z w s t) after the keyword on line `line`.
Status read_quad(TokenStream& ts, int line, const std::string& field, SlabQuad* quad);

bool parse_double(std::string_view s, double* out);
bool parse_int64(std::string_view s, int64_t* out);
// "1,2.5,-3" -> {1, 2.5, -3}: comma-separated finite numbers (command-line vectors).
bool parse_number_list(std::string_view s, std::vector<double>* out);
// Shortest text that reads back to exactly `v`.
std::string format_number(double v);

}  // namespace slf
