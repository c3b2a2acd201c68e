// SigmoidNet's text format: bit-exact round trips (both output kinds, double
// and float) and malformed text rejected with a message naming the line.

#include "backstep/sigmoid_net_text.hpp"
#include "support/sigmoid_net_testing.hpp"

namespace {

using namespace sigmoid_net_testing;

template <class T>
class SigmoidNetText : public ::testing::Test {};
TYPED_TEST_SUITE(SigmoidNetText, Scalars);

// ---- text format ----

TYPED_TEST(SigmoidNetText, TextRoundTripIsBitExact) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  Net a;
  a.initialize(77, S(3));
  auto V = a.V();
  V(0, 0) = std::numeric_limits<S>::denorm_min();
  V(1, 1) = -std::numeric_limits<S>::max();
  V(2, 2) = S(-0.0);
  V(3, 3) = S(1) / S(3);
  V(4, 4) = std::numeric_limits<S>::min();
  V(5, 0) = S(0.1);
  a.set_V(V);
  const std::string text = to_text(a);
  EXPECT_EQ(text.rfind("backstep-sigmoidnet 1\n4 10 3 linear\nV\n", 0), 0u) << text;

  Net b;
  b.initialize(1, S(1));
  std::string err;
  ASSERT_TRUE(from_text(b, text, &err)) << err;
  EXPECT_TRUE(bit_equal(a.V(), b.V()));
  EXPECT_TRUE(bit_equal(a.W(), b.W()));
  EXPECT_TRUE(std::signbit(b.V()(2, 2)));
  EXPECT_EQ(to_text(b), text);

  // CRLF line endings, extra spaces and trailing blank lines are accepted.
  std::string crlf;
  for (char ch : text) {
    if (ch == '\n') crlf += "  \r\n";
    else if (ch == ' ') crlf += " \t ";
    else crlf += ch;
  }
  crlf += "\r\n\n";
  Net c;
  ASSERT_TRUE(from_text(c, crlf, &err)) << err;
  EXPECT_TRUE(bit_equal(a.V(), c.V()));
  EXPECT_TRUE(bit_equal(a.W(), c.W()));

  // A loaded net computes what the original computes.
  const typename Net::Input x(S(0.1), S(0.2), S(0.3), S(0.4));
  Net e;
  e.initialize(77, S(3));
  Net f;
  ASSERT_TRUE(from_text(f, to_text(e), &err)) << err;
  e.forward(x);
  f.forward(x);
  EXPECT_TRUE(bit_equal(e.output(), f.output()));
}

TYPED_TEST(SigmoidNetText, TextRoundTripScaledSigmoidKeepsRange) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3, OutputKind::scaled_sigmoid>;
  typename Net::Output lo(S(0.1), S(-3.3), S(1e-7));
  typename Net::Output hi(S(0.8), S(2.7), S(0.3));
  Net a(lo, hi);
  a.initialize(5, S(0));
  const std::string text = to_text(a);
  EXPECT_EQ(text.rfind("backstep-sigmoidnet 1\n4 10 3 scaled_sigmoid\nrange ", 0), 0u) << text;
  Net b(test_lo<S>(), test_hi<S>());
  std::string err;
  ASSERT_TRUE(from_text(b, text, &err)) << err;
  EXPECT_TRUE(bit_equal(b.range_lo(), lo));
  EXPECT_TRUE(bit_equal(b.range_hi(), hi));
  EXPECT_TRUE(bit_equal(a.V(), b.V()));
  EXPECT_TRUE(bit_equal(a.W(), b.W()));
  EXPECT_EQ(to_text(b), text);
  const typename Net::Input x(S(0.1), S(-0.2), S(0.3), S(0.4));
  a.forward(x);
  b.forward(x);
  EXPECT_TRUE(bit_equal(a.output(), b.output()));
}

/// Replace the first occurrence of `from` in `s` by `to`.
std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

/// Text with its n-th line (1-based) replaced.
std::string with_line(const std::string& text, int n, const std::string& line) {
  std::string out;
  int k = 1;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t e = text.find('\n', pos);
    if (e == std::string::npos) e = text.size();
    out += (k == n ? line : text.substr(pos, e - pos)) + "\n";
    pos = e + 1;
    ++k;
  }
  return out;
}

TYPED_TEST(SigmoidNetText, MalformedTextIsRejectedWithMessage) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  using Scaled = SigmoidNet<S, 4, 10, 3, OutputKind::scaled_sigmoid>;
  Net src;
  src.initialize(9, S(0));
  const std::string good = to_text(src);
  // Lines: 1 header, 2 sizes, 3 "V", 4..13 V rows, 14 "W", 15..17 W rows.
  const std::string huge = sizeof(S) == 8 ? "1e999" : "1e39";

  struct Case {
    std::string name, text, expect;
  };
  const Case cases[] = {
      {"empty", "", "got end of text"},
      {"wrong magic", replaced(good, "backstep-sigmoidnet", "backstep-net"),
       "line 1 (header): expected 'backstep-sigmoidnet 1'"},
      {"wrong version", replaced(good, "backstep-sigmoidnet 1", "backstep-sigmoidnet 2"),
       "unsupported version"},
      {"wrong hidden size", replaced(good, "4 10 3 linear", "4 8 3 linear"),
       "expected '4 10 3 linear', got '4 8 3 linear'"},
      {"wrong input size", replaced(good, "4 10 3 linear", "5 10 3 linear"),
       "expected '4 10 3 linear'"},
      {"wrong kind", replaced(good, "4 10 3 linear", "4 10 3 scaled_sigmoid"),
       "expected '4 10 3 linear'"},
      {"missing V label", with_line(good, 3, "X"), "line 3 (V label): expected 'V'"},
      {"short V row", with_line(good, 5, "1 2 3 4"),
       "line 5 (V row 2 of 10, 5 numbers): expected 5 numbers, got 4"},
      {"long V row", with_line(good, 5, "1 2 3 4 5 6"), "expected 5 numbers, got more"},
      {"not a number", with_line(good, 6, "1 2 abc 4 5"), "number 3 'abc' is not a number"},
      {"trailing junk on number", with_line(good, 6, "1 2 3.5x 4 5"), "'3.5x' is not a number"},
      {"nan", with_line(good, 7, "1 nan 3 4 5"), "'nan' is not finite"},
      {"inf", with_line(good, 15, "inf 0 0 0 0 0 0 0 0 0 0"), "line 15 (W row 1 of 3"},
      {"overflow", with_line(good, 8, "1 2 3 4 " + huge), "'" + huge + "' is not finite"},
      {"truncated W", good.substr(0, good.rfind("\n", good.size() - 2) + 1),
       "line 17: expected W row 3 of 3, 11 numbers, got end of text (truncated)"},
      {"truncated mid-row", good.substr(0, good.size() - 10), "line 17 (W row 3 of 3"},
      {"truncated in last number", good.substr(0, good.size() - 2),
       "line 17 (W row 3 of 3, 11 numbers): missing end of line (text truncated?)"},
      {"missing final newline", good.substr(0, good.size() - 1), "missing end of line"},
      {"truncated after V", good.substr(0, good.find("W\n")), "expected 'W', got end of text"},
      {"trailing content", good + "extra\n", "line 18 (end): expected end of text"},
  };
  for (const Case& c : cases) {
    Net net;
    net.initialize(1, S(0));
    const auto V0 = net.V();
    const auto W0 = net.W();
    std::string err;
    EXPECT_FALSE(from_text(net, c.text, &err)) << c.name;
    EXPECT_NE(err.find(c.expect), std::string::npos)
        << c.name << ": message was '" << err << "', expected to contain '" << c.expect << "'";
    EXPECT_TRUE(bit_equal(net.V(), V0)) << c.name;
    EXPECT_TRUE(bit_equal(net.W(), W0)) << c.name;
    EXPECT_FALSE(from_text(net, c.text)) << c.name;  // error pointer is optional
  }

  // Scaled-sigmoid specific problems.
  Scaled ssrc(test_lo<S>(), test_hi<S>());
  const std::string sgood = to_text(ssrc);
  const Case scases[] = {
      {"linear text into scaled net", good, "expected '4 10 3 scaled_sigmoid'"},
      {"missing range", with_line(sgood, 3, "V"), "line 3 (range): expected 'range' followed by 6"},
      {"short range", with_line(sgood, 3, "range 0 1 0 1 0"), "expected 6 numbers, got 5"},
      {"lo >= hi", with_line(sgood, 3, "range 0 1 2 1 0 1"), "range.hi = 1: expected a value > range.lo"},
      {"nan range", with_line(sgood, 3, "range 0 1 nan 1 0 1"), "'nan' is not finite"},
  };
  for (const Case& c : scases) {
    Scaled net(test_lo<S>(), test_hi<S>());
    const auto V0 = net.V();
    std::string err;
    EXPECT_FALSE(from_text(net, c.text, &err)) << c.name;
    EXPECT_NE(err.find(c.expect), std::string::npos)
        << c.name << ": message was '" << err << "', expected to contain '" << c.expect << "'";
    EXPECT_TRUE(bit_equal(net.V(), V0)) << c.name;
    EXPECT_TRUE(bit_equal(net.range_lo(), test_lo<S>())) << c.name;
    EXPECT_TRUE(bit_equal(net.range_hi(), test_hi<S>())) << c.name;
  }
  std::string err;
  Net net;
  from_text(net, replaced(good, "4 10 3 linear", "4 8 3 linear"), &err);
  std::printf("  [example message] %s\n", err.c_str());
}

}  // namespace
