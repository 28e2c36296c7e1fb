#pragma once
// What the mesh readers share about text: tokens parsed strictly (the whole token or an error), numbers
// out of range kept as the values they denote, and tokens from damaged files shown safely in messages.
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>

#include "core/error.hpp"

namespace strata::reader_text {

inline bool is_space(char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Tokens from a damaged or binary file go into one-line messages, so they are shortened and made printable.
inline std::string quote(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < kMax; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    out += (c >= 32 && c < 127) ? static_cast<char>(c) : '?';
  }
  if (s.size() > kMax) out += "...";
  return out + "'";
}

// `many`: an irregular plural; empty: `one` + "s".
inline std::string plural(std::uint64_t n, std::string_view one, std::string_view many = {}) {
  if (n == 1) return "1 " + std::string(one);
  return std::to_string(n) + " " + (many.empty() ? std::string(one) + "s" : std::string(many));
}

// Plain from_chars rejects a leading '+', which some writers emit.
inline std::string_view without_plus(std::string_view tok) {
  if (tok.size() > 1 && tok.front() == '+') tok.remove_prefix(1);
  return tok;
}

template <class T>
bool parse_integer(std::string_view tok, T& out) {
  tok = without_plus(tok);
  const char* end = tok.data() + tok.size();
  auto [ptr, ec] = std::from_chars(tok.data(), end, out);
  return ec == std::errc() && ptr == end;
}

// A real literal of type T (the file's declared precision). Out-of-range literals become infinity or
// zero, as strtod would make them, so that validate_mesh reports them as the non-finite values they are
// rather than the reader as syntax errors.
template <class T = double>
bool parse_real(std::string_view tok, double& out) {
  tok = without_plus(tok);
  T value{};
  const char* end = tok.data() + tok.size();
  auto [ptr, ec] = std::from_chars(tok.data(), end, value);
  if (ptr != end) return false;
  if (ec == std::errc::result_out_of_range) {
    const std::size_t e = tok.find_first_of("eE");
    const bool tiny = e != std::string_view::npos && e + 1 < tok.size() && tok[e + 1] == '-';
    const bool negative = tok.front() == '-';
    out = tiny ? (negative ? -0.0 : 0.0)
               : (negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity());
    return true;
  }
  if (ec != std::errc()) return false;
  out = static_cast<double>(value);
  return true;
}

// Narrowing a double beyond float's range is undefined behaviour, not infinity.
inline float to_float(double v) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (v > kMax) return std::numeric_limits<float>::infinity();
  if (v < -kMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);
}

// A parser's place in its file, and errors that name the file and the place: a line number, or past
// `header_end_` in a binary file (where line numbers mean nothing) a byte offset.
class Cursor {
 protected:
  Cursor(std::string path, std::string_view buf, std::size_t header_end)
      : path_(std::move(path)), buf_(buf), header_end_(header_end) {}

  [[noreturn]] void fail(std::size_t pos, const std::string& what) const {
    throw Error(path_ + ": " + where(pos) + ": " + what);
  }
  [[noreturn]] void fail_file(const std::string& what) const { throw Error(path_ + ": " + what); }
  std::string where(std::size_t pos) const {
    if (!binary_ || pos < header_end_) {
      const auto end = buf_.begin() + static_cast<std::ptrdiff_t>(std::min(pos, buf_.size()));
      return "line " + std::to_string(1 + std::count(buf_.begin(), end, '\n'));
    }
    return "byte offset " + std::to_string(pos);
  }
  std::size_t remaining() const { return buf_.size() - pos_; }
  bool at_end() const { return pos_ >= buf_.size(); }
  void skip_space() {
    while (pos_ < buf_.size() && is_space(buf_[pos_])) ++pos_;
  }

  const std::string path_;
  const std::string_view buf_;
  std::size_t pos_ = 0;
  std::size_t header_end_;
  bool binary_ = false;
};

}  // namespace strata::reader_text
