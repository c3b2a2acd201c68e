// Floor 2: SigmoidNet's weights as text, the files `backstep identify`
// writes and `controller.direct_model.weights` names. The network itself
// (sigmoid_net.hpp) needs none of this: a firmware build never includes it.
//
// Format (version 1), one record per line, numbers separated by single
// spaces, written with max_digits10 significant digits ("%.17g" for double,
// "%.9g" for float) so that to_text → from_text is bit-exact:
//
//     backstep-sigmoidnet 1
//     <In> <Hidden> <Out> <kind>              kind: linear | scaled_sigmoid
//     range <lo_1> <hi_1> ... <lo_Out> <hi_Out>   (only for scaled_sigmoid)
//     V
//     <Hidden lines of In+1 numbers: row h = bias_h, V(h,1), ..., V(h,In)>
//     W
//     <Out lines of Hidden+1 numbers: row o = bias_o, W(o,1), ..., W(o,Hidden)>
//
// Every line, the last W row included, ends in "\n" or "\r\n" (so a file cut
// inside its last number is detected); runs of spaces/tabs separate numbers;
// trailing blank lines are allowed, anything else after the last W row is an
// error. Every number must be finite. Numbers go through snprintf/strtod, so
// the C locale's '.' decimal point is assumed (the default unless the program
// calls setlocale).
//
// Not real-time safe: both directions allocate.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <type_traits>

#include "backstep/sigmoid_net.hpp"

namespace backstep {

namespace text_detail {

template <class Scalar>
inline void append_number(std::string& out, Scalar v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", std::numeric_limits<Scalar>::max_digits10, double(v));
  out += buf;
}

template <class Scalar>
Scalar parse_scalar(const char* s, char** end) noexcept {
  if constexpr (std::is_same_v<Scalar, float>) {
    return std::strtof(s, end);
  } else if constexpr (std::is_same_v<Scalar, double>) {
    return std::strtod(s, end);
  } else {
    return Scalar(std::strtold(s, end));
  }
}

inline bool is_blank(char c) noexcept { return c == ' ' || c == '\t' || c == '\r'; }

/// Line-by-line reader over the text; keeps the 1-based line number.
class LineReader {
 public:
  explicit LineReader(const std::string& text) : text_(text) {}
  bool next(std::string& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string::npos) end = text_.size();
    line.assign(text_, pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    terminated_ = end < text_.size();
    pos_ = end + 1;
    ++line_no_;
    return true;
  }
  int line_no() const noexcept { return line_no_; }
  /// Whether the last line read ended in '\n'.
  bool terminated() const noexcept { return terminated_; }

 private:
  const std::string& text_;
  bool terminated_ = false;
  std::size_t pos_ = 0;
  int line_no_ = 0;
};

/// Whitespace-separated tokens of a line.
inline int split_tokens(const std::string& line, std::string* tokens, int max_tokens) {
  int n = 0;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && !is_blank(line[j])) ++j;
    if (n < max_tokens) tokens[n] = line.substr(i, j - i);
    ++n;
    i = j;
  }
  return n;
}

inline std::string quote_line(const std::string& line) {
  constexpr std::size_t kMax = 80;
  return "'" + (line.size() > kMax ? line.substr(0, kMax) + "..." : line) + "'";
}

/// Parses exactly `count` finite numbers from line[start..]; on failure sets
/// `why` to a description ("expected 5 numbers, got 4", ...).
template <class Scalar>
bool parse_numbers(const std::string& line, std::size_t start, Scalar* out, int count,
                   std::string& why) {
  const char* p = line.c_str() + start;
  const char* const end = line.c_str() + line.size();
  for (int k = 0; k < count; ++k) {
    while (p < end && is_blank(*p)) ++p;
    if (p >= end) {
      why = "expected " + std::to_string(count) + " numbers, got " + std::to_string(k);
      return false;
    }
    const char* tok_end = p;
    while (tok_end < end && !is_blank(*tok_end)) ++tok_end;
    const std::string tok(p, tok_end);
    char* num_end = nullptr;
    const Scalar v = parse_scalar<Scalar>(p, &num_end);
    if (num_end != tok_end) {
      why = "number " + std::to_string(k + 1) + " '" + tok + "' is not a number";
      return false;
    }
    if (!std::isfinite(v)) {
      why = "number " + std::to_string(k + 1) + " '" + tok + "' is not finite (as " +
            (std::is_same_v<Scalar, float> ? "float" : "double") + ")";
      return false;
    }
    out[k] = v;
    p = tok_end;
  }
  while (p < end && is_blank(*p)) ++p;
  if (p < end) {
    why = "expected " + std::to_string(count) + " numbers, got more";
    return false;
  }
  return true;
}

}  // namespace text_detail

/// The weights (and range, for scaled_sigmoid) of `net` in the text format
/// of the file comment. Not real-time safe.
template <class Scalar, int In, int Hidden, int Out, OutputKind Kind>
std::string to_text(const SigmoidNet<Scalar, In, Hidden, Out, Kind>& net) {
  std::string s;
  s.reserve(std::size_t(32) * std::size_t((In + 1) * Hidden + (Hidden + 1) * Out + 2 * Out) +
            64);
  s += "backstep-sigmoidnet 1\n";
  s += std::to_string(In) + " " + std::to_string(Hidden) + " " + std::to_string(Out) + " " +
       output_kind_name(Kind) + "\n";
  if constexpr (Kind == OutputKind::scaled_sigmoid) {
    s += "range";
    for (int o = 0; o < Out; ++o) {
      s += ' ';
      text_detail::append_number(s, net.range_lo()(o));
      s += ' ';
      text_detail::append_number(s, net.range_hi()(o));
    }
    s += '\n';
  }
  s += "V\n";
  for (int h = 0; h < Hidden; ++h) {
    for (int c = 0; c <= In; ++c) {
      if (c) s += ' ';
      text_detail::append_number(s, net.V()(h, c));
    }
    s += '\n';
  }
  s += "W\n";
  for (int o = 0; o < Out; ++o) {
    for (int c = 0; c <= Hidden; ++c) {
      if (c) s += ' ';
      text_detail::append_number(s, net.W()(o, c));
    }
    s += '\n';
  }
  return s;
}

namespace text_detail {

/// from_text's parser: every check first, then the net is set (or left
/// unchanged and `msg` says why).
template <class Scalar, int In, int Hidden, int Out, OutputKind Kind>
bool parse(SigmoidNet<Scalar, In, Hidden, Out, Kind>& net, const std::string& text, std::string& msg) {
  using Net = SigmoidNet<Scalar, In, Hidden, Out, Kind>;
  using WeightsV = typename Net::WeightsV;
  using WeightsW = typename Net::WeightsW;
  using Output = typename Net::Output;
  LineReader reader(text);
  std::string line;
  std::string tokens[5];
  auto at = [&](const std::string& what) {
    return "line " + std::to_string(reader.line_no()) + " (" + what + "): ";
  };
  auto eot = [&](const std::string& what) {
    msg = "line " + std::to_string(reader.line_no() + 1) + ": expected " + what +
          ", got end of text (truncated)";
    return false;
  };

  // Header.
  const std::string header = "backstep-sigmoidnet 1";
  if (!reader.next(line)) return eot("header '" + header + "'");
  {
    const int n = split_tokens(line, tokens, 5);
    if (n < 1 || tokens[0] != "backstep-sigmoidnet") {
      msg = at("header") + "expected '" + header + "', got " + quote_line(line);
      return false;
    }
    if (n != 2 || tokens[1] != "1") {
      msg = at("header") + "unsupported version, expected '" + header + "', got " +
            quote_line(line);
      return false;
    }
  }

  // Sizes and kind.
  const std::string sizes = std::to_string(In) + " " + std::to_string(Hidden) + " " +
                            std::to_string(Out) + " " + output_kind_name(Kind);
  if (!reader.next(line)) return eot("'" + sizes + "' (in hidden out kind)");
  {
    const int n = split_tokens(line, tokens, 5);
    const bool ok = n == 4 && tokens[0] == std::to_string(In) &&
                    tokens[1] == std::to_string(Hidden) && tokens[2] == std::to_string(Out) &&
                    tokens[3] == output_kind_name(Kind);
    if (!ok) {
      msg = at("in hidden out kind") + "expected '" + sizes + "', got " +
            quote_line(line);
      return false;
    }
  }

  std::string why;
  Output lo = net.range_lo();
  Output hi = net.range_hi();
  if constexpr (Kind == OutputKind::scaled_sigmoid) {
    const std::string what = "range with " + std::to_string(2 * Out) + " numbers";
    if (!reader.next(line)) return eot("'range lo_1 hi_1 ...' (" + what + ")");
    const int n = split_tokens(line, tokens, 1);
    if (n < 1 || tokens[0] != "range") {
      msg = at("range") + "expected 'range' followed by " + std::to_string(2 * Out) +
            " numbers, got " + quote_line(line);
      return false;
    }
    Scalar r[2 * Out];
    if (!parse_numbers(line, line.find("range") + 5, r, 2 * Out, why)) {
      msg = at("range") + why;
      return false;
    }
    for (int o = 0; o < Out; ++o) {
      lo(o) = r[2 * o];
      hi(o) = r[2 * o + 1];
    }
    if (const ParamError e = Net::validate_range(lo, hi); !e.ok()) {
      msg = at("range") + e.message();
      return false;
    }
  }

  WeightsV V;
  WeightsW W;
  constexpr int kRowCapacity = (In > Hidden ? In : Hidden) + 1;
  Scalar row[kRowCapacity];
  auto read_block = [&](const char* name, int rows, int cols, auto& M) {
    const std::string label = name;
    if (!reader.next(line)) return eot("'" + label + "'");
    if (split_tokens(line, tokens, 2) != 1 || tokens[0] != label) {
      msg = at(label + " label") + "expected '" + label + "', got " + quote_line(line);
      return false;
    }
    for (int r = 0; r < rows; ++r) {
      const std::string what = label + " row " + std::to_string(r + 1) + " of " +
                               std::to_string(rows) + ", " + std::to_string(cols) + " numbers";
      if (!reader.next(line)) return eot(what);
      if (!parse_numbers(line, 0, row, cols, why)) {
        msg = at(what) + why;
        return false;
      }
      if (!reader.terminated()) {  // a cut inside the last number still parses
        msg = at(what) + "missing end of line (text truncated?)";
        return false;
      }
      // (the capacity bound is implied by cols; it tells GCC's -Warray-bounds so)
      for (int c = 0; c < cols && c < kRowCapacity; ++c) M(r, c) = row[c];
    }
    return true;
  };
  if (!read_block("V", Hidden, In + 1, V)) return false;
  if (!read_block("W", Out, Hidden + 1, W)) return false;

  while (reader.next(line)) {
    if (split_tokens(line, tokens, 1) != 0) {
      msg = at("end") + "expected end of text after the last W row, got " +
            quote_line(line);
      return false;
    }
  }

  // Everything is checked: neither call below can throw.
  if constexpr (Kind == OutputKind::scaled_sigmoid) net.set_range(lo, hi);
  net.set_weights(V, W);
  return true;
}

}  // namespace text_detail

/// Loads weights (and, for scaled_sigmoid, the range) into `net` from text
/// written by to_text. On any problem (wrong header/version, sizes or kind
/// that do not match the net's type, missing or extra numbers, non-numbers,
/// non-finite values, lo ≥ hi, truncation, trailing content) returns false,
/// leaves the net unchanged and, if `error` is given, stores a message
/// naming the line and what was expected. On success resets momentum and
/// invalidates the last forward. Not real-time safe.
template <class Scalar, int In, int Hidden, int Out, OutputKind Kind>
bool from_text(SigmoidNet<Scalar, In, Hidden, Out, Kind>& net, const std::string& text,
               std::string* error = nullptr) {
  std::string msg;
  if (text_detail::parse(net, text, msg)) return true;
  if (error) *error = msg;
  return false;
}

}  // namespace backstep
