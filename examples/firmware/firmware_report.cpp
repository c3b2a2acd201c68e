#include "firmware_report.hpp"

#include <cmath>
#include <cstring>

LineWriter::LineWriter(char* buffer, std::size_t size) noexcept : begin_(buffer), p_(buffer), end_(buffer + size - 1) {
  *p_ = '\0';
}

void LineWriter::put(char c) noexcept {
  if (p_ < end_) *p_++ = c;
  *p_ = '\0';
}

LineWriter& LineWriter::text(const char* s) noexcept {
  while (*s) put(*s++);
  return *this;
}

LineWriter& LineWriter::uint(std::uint32_t v) noexcept {
  char digits[10];
  int n = 0;
  do {
    digits[n++] = char('0' + v % 10);
    v /= 10;
  } while (v);
  while (n) put(digits[--n]);
  return *this;
}

LineWriter& LineWriter::fixed(float v, int decimals) noexcept {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  const int exponent = int((b >> 23) & 0xffu);
  if (exponent == 0xff) return text((b & 0x7fffffu) ? "nan" : (b >> 31) ? "-inf" : "inf");
  if (b >> 31) put('-');
  if (decimals < 0) decimals = 0;
  if (decimals > 6) decimals = 6;
  // |v| = m 2^e exactly; N = round(|v| 10^d) in integers: m 10^d < 2^44.
  const std::uint64_t m = exponent ? ((b & 0x7fffffu) | 0x800000u) : (b & 0x7fffffu);
  const int e = (exponent ? exponent : 1) - 127 - 23;
  std::uint64_t scale = 1;
  for (int i = 0; i < decimals; ++i) scale *= 10;
  std::uint64_t n = m * scale;
  if (e >= 0) {
    if (e > 19) return text("overflow");  // |v| ≥ 2^43: beyond any figure this summary prints
    n <<= e;
  } else if (-e >= 64) {
    n = 0;
  } else {
    const int s = -e;
    const std::uint64_t q = n >> s, rem = n & ((std::uint64_t(1) << s) - 1), half = std::uint64_t(1) << (s - 1);
    n = q + ((rem > half || (rem == half && (q & 1))) ? 1 : 0);
  }
  const std::uint64_t whole = n / scale, frac = n % scale;
  char digits[20];
  int k = 0;
  std::uint64_t w = whole;
  do {
    digits[k++] = char('0' + w % 10);
    w /= 10;
  } while (w);
  while (k) put(digits[--k]);
  if (decimals) {
    put('.');
    std::uint64_t div = scale / 10;
    for (int i = 0; i < decimals; ++i, div /= 10) put(char('0' + (frac / div) % 10));
  }
  return *this;
}

LineWriter& LineWriter::bits(float v) noexcept {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  for (int shift = 28; shift >= 0; shift -= 4) put("0123456789abcdef"[(b >> shift) & 0xfu]);
  return *this;
}

void format_summary(const FirmwareStats& s, LineWriter& w) noexcept {
  w.text("firmware ").text(s.reference).text("/").text(s.controller).text(": ").uint(s.periods).text(" periods, faults ").uint(s.faults);
  w.text(", plant faults ").uint(s.plant_faults).text(", last error ").fixed(s.last_error, 4);
  w.text(" m, max error after 30 s ").fixed(s.max_error_after_3000, 4).text(" m, max |tau| ");
  w.fixed(s.max_abs_torque, 3).text(" N m, gains [").fixed(s.gains[0], 3).text(" ").fixed(s.gains[1], 3);
  w.text(" ").fixed(s.gains[2], 3).text("], torque [").fixed(s.torque[0], 3).text(" ").fixed(s.torque[1], 3);
  w.text("]");
  if (s.path_error) w.text(", invalid waypoint path: ").text(s.path_error);
}

void format_bits(const FirmwareStats& s, LineWriter& w) noexcept {
  w.text("firmware-bits ").text(s.reference).text("/").text(s.controller);
  const float values[] = {s.last_error, s.max_error_after_3000, s.max_abs_torque, s.torque[0], s.torque[1],
                          s.gains[0],   s.gains[1],             s.gains[2]};
  for (float v : values) w.text(" ").bits(v);
}

bool firmware_stats_ok(const FirmwareStats& s, std::uint32_t expected_periods) noexcept {
  bool ok = s.periods == expected_periods && s.faults == 0 && s.plant_faults == 0 && !s.path_error;
  ok = ok && std::isfinite(s.max_error_after_3000) && s.max_error_after_3000 < 0.1f;
  ok = ok && std::isfinite(s.max_abs_torque) && s.max_abs_torque <= 10.f;
  for (int i = 0; i < 3; ++i) ok = ok && std::isfinite(s.gains[i]);
  return ok && s.gains[1] >= 1.f && s.gains[1] <= 400.f && s.gains[2] >= 0.5f && s.gains[2] <= 80.f;
}
