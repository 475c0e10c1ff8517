#include "converters/text_tokens.h"

#include <charconv>
#include <cmath>

namespace slf {

TokenStream::TokenStream(std::string_view text, std::string file_name) : file_(std::move(file_name)) {
  int line = 1;
  size_t i = 0;
  while (i < text.size()) {
    char c = text[i];
    if (c == '\n') { ++line; ++i; continue; }
    if (c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v' || c == '\0') { ++i; continue; }
    size_t start = i;
    while (i < text.size() && !(text[i] == ' ' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n' ||
                                text[i] == '\f' || text[i] == '\v' || text[i] == '\0' || text[i] == '#'))
      ++i;
    tokens_.push_back({std::string(text.substr(start, i - start)), line});
  }
}

std::string TokenStream::where(int line) const { return "'" + file_ + "' line " + std::to_string(line) + ": "; }

std::string TokenStream::got(int line) const {
  if (done()) return "end of file";
  std::string s = "\"" + tokens_[pos_].text;
  for (size_t j = pos_ + 1; j < tokens_.size() && tokens_[j].line == tokens_[pos_].line && j < pos_ + 6; ++j)
    s += " " + tokens_[j].text;
  (void)line;
  return s + "\"";
}

StatusOr<double> TokenStream::number(int line, const std::string& field, const std::string& what) {
  double v;
  if (done() || !parse_double(tokens_[pos_].text, &v)) {
    int at = done() ? line : tokens_[pos_].line;
    return FormatError(where(at) + field + ": " + what + ", got " + got(line));
  }
  ++pos_;
  return v;
}

StatusOr<int64_t> TokenStream::integer(int line, const std::string& field, const std::string& what, int64_t lo,
                                       int64_t hi) {
  int64_t v;
  if (done() || tokens_[pos_].line != line || !parse_int64(tokens_[pos_].text, &v) || v < lo || v > hi)
    return FormatError(where(line) + field + ": expected " + what + " (integer in " + std::to_string(lo) + ".." +
                       std::to_string(hi) + "), got " + (done() || tokens_[pos_].line != line ? "nothing" : got(line)));
  ++pos_;
  return v;
}

StatusOr<std::string> TokenStream::word(int line, const std::string& field, const std::string& what) {
  if (done() || tokens_[pos_].line != line)
    return FormatError(where(line) + field + ": expected " + what + ", got nothing");
  return tokens_[pos_++].text;
}

StatusOr<std::pair<int64_t, int64_t>> TokenStream::integer_pair(int line, const std::string& field, int64_t lo,
                                                                int64_t hi) {
  std::string seen;
  for (size_t j = pos_; j < tokens_.size() && tokens_[j].line == line; ++j) seen += (seen.empty() ? "" : " ") + tokens_[j].text;
  int64_t a, b;
  bool ok = pos_ + 1 < tokens_.size() && tokens_[pos_].line == line && tokens_[pos_ + 1].line == line &&
            parse_int64(tokens_[pos_].text, &a) && parse_int64(tokens_[pos_ + 1].text, &b) && a >= lo && a <= hi &&
            b >= lo && b <= hi && (pos_ + 2 >= tokens_.size() || tokens_[pos_ + 2].line != line);
  if (!ok)
    return FormatError(where(line) + field + ": expected 2 positive integers (at most " + std::to_string(hi) +
                       "), got \"" + seen + "\"");
  pos_ += 2;
  return std::make_pair(a, b);
}

Status read_quad(TokenStream& ts, int line, const std::string& field, SlabQuad* q) {
  for (int c = 0; c < 4; ++c) {
    std::string what = "corner " + std::to_string(c) + ": expected 6 numbers x y z w s t";
    double* dst[6] = {&(*q)[c].x, &(*q)[c].y, &(*q)[c].z, &(*q)[c].w, &(*q)[c].s, &(*q)[c].t};
    for (double* d : dst) {
      SLF_ASSIGN_OR_RETURN(*d, ts.number(line, field, what));
    }
  }
  return Status::Ok();
}

bool parse_double(std::string_view s, double* out) {
  if (s.empty()) return false;
  if (s[0] == '+') s.remove_prefix(1);
  double v;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

bool parse_int64(std::string_view s, int64_t* out) {
  if (s.empty()) return false;
  if (s[0] == '+') s.remove_prefix(1);
  int64_t v;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return false;
  *out = v;
  return true;
}

bool parse_number_list(std::string_view s, std::vector<double>* out) {
  out->clear();
  while (true) {
    size_t comma = s.find(',');
    double v;
    if (!parse_double(s.substr(0, comma), &v)) return false;
    out->push_back(v);
    if (comma == std::string_view::npos) return true;
    s.remove_prefix(comma + 1);
  }
}

std::string format_number(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace slf
