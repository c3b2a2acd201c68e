// The firmware run's summary, the same text on the host and on the target:
// formatted without printf (newlib-nano's float printf would pull in the
// heap through dtoa), and the pass criteria of the firmware test.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware.hpp"

/// Appends text to a fixed buffer; truncates, always NUL-terminated.
class LineWriter {
 public:
  LineWriter(char* buffer, std::size_t size) noexcept;
  LineWriter& text(const char* s) noexcept;
  LineWriter& uint(std::uint32_t v) noexcept;
  /// `v` rounded to `decimals` (≤ 6) digits as printf's "%.Nf" would print
  /// it: from the float's exact binary value, ties to even.
  LineWriter& fixed(float v, int decimals) noexcept;
  /// The float's IEEE-754 bits, 8 hex digits: exact, for the host/target comparison.
  LineWriter& bits(float v) noexcept;
  const char* c_str() const noexcept { return begin_; }

 private:
  void put(char c) noexcept;
  char* begin_;
  char* p_;
  char* end_;
};

/// "firmware circle/adaptive-nn: 12000 periods, faults 0, ..., torque [a b]"
void format_summary(const FirmwareStats& s, LineWriter& w) noexcept;
/// "firmware-bits circle/adaptive-nn <last_error> <max_error> <max|τ|> <τ_R> <τ_L> <K_x> <K_y> <K_θ>" (hex bits)
void format_bits(const FirmwareStats& s, LineWriter& w) noexcept;
/// The test's claims: every period ran, no controller or plant fault,
/// finite torques within the 10 N m wheel limit, finite gains within the
/// tuner's bounds (K_y in [1, 400], K_θ in [0.5, 80]), and the position
/// error settled below 0.1 m after the first 30 s.
bool firmware_stats_ok(const FirmwareStats& s, std::uint32_t expected_periods) noexcept;
