// Scenario loading: YAML text → a private node tree that remembers where
// every value came from (file and line, or an override) → overrides applied on the
// tree → the key table walks it into a ScenarioConfig → the core's own
// validators have the last word. See config_loader.hpp.
#include "backstep_io/config_loader.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <string_view>
#include <type_traits>
#include <utility>

#include "backstep/sigmoid_net_text.hpp"

namespace backstep::io {

namespace {
std::string located(const std::string& file, int line) {
  return line > 0 ? file + ":" + std::to_string(line) : file;
}
}  // namespace

ConfigError::ConfigError(std::string file_, int line_, std::string key_, std::string detail_)
    : std::runtime_error(located(file_, line_) + ": " + detail_),
      file(std::move(file_)),
      line(line_),
      key(std::move(key_)),
      detail(std::move(detail_)) {}

namespace {

namespace fs = std::filesystem;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------
// The node tree: YAML with provenance.

struct Origin {
  std::string file;          ///< display name: the path as given, or the overrides' name ("--set")
  int line = 0;              ///< 1-based, 0 unknown
  std::string dir;           ///< what relative paths in this node are relative to ("" = cwd)
  bool is_override = false;  ///< the value came from an override, not from a file
};

bool from_override(const Origin& o) { return o.is_override; }

[[noreturn]] void fail(const Origin& at, const std::string& key, const std::string& detail) {
  throw ConfigError(at.file, at.line, key, detail);
}

struct Entry;
struct Node {
  enum class Kind { null, scalar, map, seq };
  Kind kind = Kind::null;
  std::string text;     ///< scalar text as written
  bool quoted = false;  ///< quoted or tagged !!str: always a string, never a number
  Origin at;
  std::vector<Entry> map;  ///< in file order
  std::vector<Node> seq;
};
struct Entry {
  std::string key;
  Origin at;  ///< where the key is
  Node value;
};

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::string join_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

// YAML aliases share one node in yaml-cpp, but the tree below copies every
// reference: ten anchors of ten references each would make a billion nodes. A
// scenario has a few hundred nodes (an inline waypoint list a few thousand),
// so a document may expand to at most kMaxNodes nodes, kMaxDepth deep; the
// depth cap also bounds the recursion (a chain of anchors nests deeper than
// the text looks).
constexpr std::size_t kMaxNodes = 100000;
constexpr int kMaxDepth = 64;

/// What the expansion of one document has used so far.
struct Expansion {
  std::size_t nodes = 0;
};

[[noreturn]] void fail_expansion(const Origin& at, const std::string& path, const std::string& what) {
  // A path 64 levels deep is mostly "[0]": the message shows its start.
  const std::string shown_path = path.size() > 48 ? path.substr(0, 48) + "..." : path;
  fail(at, path, (path.empty() ? std::string() : shown_path + ": ") + what +
                     " (each YAML alias expands to a copy; a long waypoint list belongs in trajectory.csv)");
}

/// `key_line` is the line of the innermost map key above this value: where
/// the reference is written (an alias's own mark is its anchor's).
Node from_yaml(const YAML::Node& y, const Origin& file, int fallback_line, int key_line, const std::string& path,
               int depth, Expansion& used) {
  Node n;
  n.at = file;
  // A null value's mark points at the next token: use the key's line.
  // Override values have no line worth showing: they are named by their origin ("--set").
  n.at.line = from_override(file)                       ? 0
              : (y.IsNull() || y.Mark().is_null()) ? fallback_line
                                                   : y.Mark().line + 1;
  Origin holder = file;
  holder.line = from_override(file) ? 0 : key_line;
  if (++used.nodes > kMaxNodes)
    fail_expansion(holder, path, "the document expands to more than " + std::to_string(kMaxNodes) + " values");
  if (depth > kMaxDepth)
    fail_expansion(holder, path, "nested more than " + std::to_string(kMaxDepth) + " levels deep");
  switch (y.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      n.kind = Node::Kind::null;
      break;
    case YAML::NodeType::Scalar:
      n.kind = Node::Kind::scalar;
      n.text = y.Scalar();
      n.quoted = y.Tag() == "!" || y.Tag() == "tag:yaml.org,2002:str";
      break;
    case YAML::NodeType::Sequence: {
      n.kind = Node::Kind::seq;
      std::size_t i = 0;
      for (const YAML::Node& item : y) {
        n.seq.push_back(from_yaml(item, file, n.at.line, key_line, path + "[" + std::to_string(i) + "]", depth + 1, used));
        ++i;
      }
      break;
    }
    case YAML::NodeType::Map: {
      n.kind = Node::Kind::map;
      // yaml-cpp 0.7 keeps duplicate keys; a YAML map must not have them.
      std::map<std::string, int> first_line;
      for (auto it = y.begin(); it != y.end(); ++it) {
        Origin key_at = file;
        key_at.line = from_override(file) || it->first.Mark().is_null() ? n.at.line : it->first.Mark().line + 1;
        if (!it->first.IsScalar())
          fail(key_at, path, (path.empty() ? std::string("top level") : path) +
                                 ": map keys must be plain names, not lists or maps");
        const std::string key = it->first.Scalar();
        const std::string full = join_path(path, key);
        const auto [pos, inserted] = first_line.emplace(key, key_at.line);
        if (!inserted)
          fail(key_at, full, full + ": duplicate key (first given at line " + std::to_string(pos->second) + ")");
        n.map.push_back({key, key_at, from_yaml(it->second, file, key_at.line, key_at.line, full, depth + 1, used)});
      }
      break;
    }
  }
  return n;
}

/// Parse YAML text; parse errors become ConfigErrors with their line.
Node parse_yaml(const std::string& text, const Origin& file, const std::string& key_for_errors) {
  YAML::Node y;
  try {
    y = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    Origin at = file;
    if (!e.mark.is_null() && !from_override(file)) at.line = e.mark.line + 1;
    const std::string what = key_for_errors.empty() ? "not valid YAML: " : key_for_errors + ": not valid YAML: ";
    fail(at, key_for_errors, what + e.msg);
  }
  Expansion used;
  return from_yaml(y, file, 1, 1, "", 0, used);
}

std::string read_text_file(const std::string& path, std::string* error) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    *error = "is a directory, not a file";
    return {};
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    *error = std::strerror(errno);
    return {};
  }
  std::string s;
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  const bool bad = std::ferror(f) != 0;
  std::fclose(f);
  if (bad) *error = "read error";
  return s;
}

/// A relative path inside a node is relative to the node's directory.
std::string resolve_path(const Origin& at, const std::string& p) {
  if (p.empty() || fs::path(p).is_absolute() || at.dir.empty()) return p;
  return (fs::path(at.dir) / p).lexically_normal().string();
}

std::string kind_name(const Node& n);

/// How a value is shown in a message: as written, shortened, on one line.
std::string shown(const Node& n) {
  if (n.kind == Node::Kind::map) return "{...}";
  if (n.kind == Node::Kind::seq) return "[...]";
  if (n.kind == Node::Kind::null) return "(empty)";
  std::string s;
  for (char c : n.text) {
    if (c == '\n') s += "\\n";
    else if (c == '\r') s += "\\r";
    else if (c == '\t') s += "\\t";
    else s += c;
  }
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return n.quoted ? "\"" + s + "\"" : s;
}

// ---------------------------------------------------------------------------
// Scalars, strictly (YAML 1.2 core schema: a quoted "5" is a string).

bool is_yaml_number_syntax(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  const std::string_view r = s.substr(i);
  if (r == ".inf" || r == ".Inf" || r == ".INF") return true;
  if (i == 0 && (r == ".nan" || r == ".NaN" || r == ".NAN")) return true;
  std::size_t digits = 0;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++exp_digits;
    if (exp_digits == 0) return false;
  }
  return i == s.size();
}

/// Text → double for a YAML number, or false. Locale-independent.
bool parse_double(std::string_view s, double* out) {
  if (!is_yaml_number_syntax(s)) return false;
  const bool neg = !s.empty() && s[0] == '-';
  std::string_view body = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? s.substr(1) : s;
  if (body.size() == 4 && body[0] == '.' && (body[1] == 'i' || body[1] == 'I')) {
    *out = neg ? -kInf : kInf;
    return true;
  }
  if (body.size() == 4 && body[0] == '.' && (body[1] == 'n' || body[1] == 'N')) {
    *out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  double v = 0;
  const auto r = std::from_chars(body.data(), body.data() + body.size(), v);
  if (r.ec != std::errc() || r.ptr != body.data() + body.size()) return false;  // out of range too
  *out = neg ? -v : v;
  return true;
}

bool looks_like_number(const Node& n) {
  double v;
  return n.kind == Node::Kind::scalar && !n.quoted && parse_double(n.text, &v);
}

bool parse_bool(const Node& n, bool* out) {
  if (n.kind != Node::Kind::scalar || n.quoted) return false;
  if (n.text == "true" || n.text == "True" || n.text == "TRUE") return *out = true, true;
  if (n.text == "false" || n.text == "False" || n.text == "FALSE") return *out = false, true;
  return false;
}

std::string kind_name(const Node& n) {
  bool b;
  switch (n.kind) {
    case Node::Kind::null: return "nothing (an empty value)";
    case Node::Kind::map: return "a map";
    case Node::Kind::seq: return "a list of " + std::to_string(n.seq.size());
    case Node::Kind::scalar:
      if (n.quoted) return "a quoted string";
      if (looks_like_number(n)) return "a number";
      if (parse_bool(n, &b)) return "a boolean";
      return "a string";
  }
  return "a value";
}

std::string format_number(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest form that reads back exactly
  return std::string(buf, r.ptr);
}

// ---------------------------------------------------------------------------
// Range checks: a predicate and the words for it.

struct Check {
  bool (*ok)(double);
  const char* text;  ///< e.g. "> 0"; empty: any finite value
};
const Check kFinite{[](double v) { return std::isfinite(v); }, ""};
const Check kPositive{[](double v) { return std::isfinite(v) && v > 0; }, "> 0"};
const Check kNonNegative{[](double v) { return std::isfinite(v) && v >= 0; }, ">= 0"};
const Check kPositiveOrInf{[](double v) { return v > 0; }, "> 0 or .inf (no limit)"};  // NaN fails
const Check kSubsteps{[](double v) { return v >= 1 && v <= 10000; }, "in [1, 10000]"};
const Check kUnitInterval{[](double v) { return v >= 0 && v <= 1; }, "in [0, 1]"};
const Check kNotNan{[](double v) { return !std::isnan(v); }, "a number or .inf (not .nan)"};
const Check kNonZero{[](double v) { return std::isfinite(v) && v != 0; }, "!= 0 (negative: backwards)"};
const Check kDirection{[](double v) { return v == 1 || v == -1; }, "+1 (counter-clockwise) or -1 (clockwise)"};
const Check kPathSamples{[](double v) { return v >= 2 && v <= PurePursuitParams<double>::kMaxPathSamples; }, "in [2, 128]"};
const Check kHorizon{[](double v) { return v >= 1 && v <= 500; }, "in [1, 500]"};
const Check kIterations{[](double v) { return v >= 1 && v <= 100000; }, "in [1, 100000]"};
const Check kAngle{[](double v) { return v > 0 && v <= EIGEN_PI; }, "in (0, pi]"};

std::string unit_suffix(const std::string& unit) { return unit.empty() ? "" : " [" + unit + "]"; }

std::string expected_number(const Check& c, const std::string& unit, bool integer = false) {
  const std::string noun = integer ? "an integer" : "a number";
  const std::string s = c.text[0] ? noun + " " + c.text : std::string("a finite ") + (integer ? "integer" : "number");
  return s + unit_suffix(unit);
}

/// `NAME = VALUE: expected ..., got ...` (the value part only for scalars);
/// `name` is what the message calls the value (`initial_pose[1]`), `key` the key.
[[noreturn]] void fail_type_as(const Node& n, const std::string& key, const std::string& name,
                               const std::string& expected) {
  const std::string lhs = n.kind == Node::Kind::scalar ? name + " = " + shown(n) : name;
  fail(n.at, key, lhs + ": expected " + expected + ", got " + kind_name(n));
}
[[noreturn]] void fail_type(const Node& n, const std::string& key, const std::string& expected) {
  fail_type_as(n, key, key, expected);
}

double get_number(const Node& n, const std::string& key, const Check& c, const std::string& unit) {
  double v = 0;
  if (n.kind != Node::Kind::scalar || n.quoted || !parse_double(n.text, &v))
    fail_type(n, key, expected_number(c, unit));
  if (!c.ok(v)) fail(n.at, key, key + " = " + shown(n) + ": expected " + expected_number(c, unit));
  return v;
}

long get_integer(const Node& n, const std::string& key, const Check& c, const std::string& unit) {
  const std::string expected = expected_number(c, unit, true);
  std::string_view s = n.text;
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  long v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (n.kind != Node::Kind::scalar || n.quoted || s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size())
    fail_type(n, key, expected);
  if (!c.ok(double(v))) fail(n.at, key, key + " = " + shown(n) + ": expected " + expected);
  return v;
}

/// A fixed-length list of numbers; `units` has one entry per element.
/// `name` is what messages call the list (a row of a list: `key[3]`).
template <int N>
Eigen::Matrix<double, N, 1> get_vector(const Node& n, const std::string& key, const std::string& name,
                                       const Check& c, const std::vector<std::string>& units) {
  const std::string all_units = join(units, ", ");
  const std::string expected = "a list of " + std::to_string(N) + " numbers" + unit_suffix(all_units);
  if (n.kind != Node::Kind::seq || n.seq.size() != std::size_t(N)) fail_type_as(n, key, name, expected);
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) {
    const std::string elem = name + "[" + std::to_string(i) + "]";
    const Node& e = n.seq[std::size_t(i)];
    double x = 0;
    if (e.kind != Node::Kind::scalar || e.quoted || !parse_double(e.text, &x))
      fail_type_as(e, key, elem, expected_number(c, units[std::size_t(i)]));
    if (!c.ok(x)) fail(e.at, key, elem + " = " + shown(e) + ": expected " + expected_number(c, units[std::size_t(i)]));
    v[i] = x;
  }
  return v;
}

/// A per-wheel pair [right, left]; one number means both wheels.
Vec2<double> get_pair(const Node& n, const std::string& key, const Check& c, const std::string& unit) {
  if (n.kind == Node::Kind::seq) return get_vector<2>(n, key, key, c, {unit, unit});
  if (n.kind == Node::Kind::scalar && !n.quoted && looks_like_number(n))
    return Vec2<double>::Constant(get_number(n, key, c, unit));
  fail_type(n, key, expected_number(c, unit) + " or a list [right, left] of 2");
}

/// A list of rows of N numbers, at least `min_rows` of them.
template <int N>
std::vector<Eigen::Matrix<double, N, 1>> get_rows(const Node& n, const std::string& key,
                                                  const std::vector<std::string>& units, std::size_t min_rows,
                                                  const char* row_shape) {
  const std::string expected = std::string("a list of at least ") + std::to_string(min_rows) + " " + row_shape +
                               " rows" + unit_suffix(join(units, ", "));
  if (n.kind != Node::Kind::seq) fail_type(n, key, expected);
  if (n.seq.size() < min_rows)
    fail(n.at, key, key + ": expected " + expected + ", got " + std::to_string(n.seq.size()));
  std::vector<Eigen::Matrix<double, N, 1>> rows;
  for (std::size_t i = 0; i < n.seq.size(); ++i)
    rows.push_back(get_vector<N>(n.seq[i], key, key + "[" + std::to_string(i) + "]", kFinite, units));
  return rows;
}

std::string get_string(const Node& n, const std::string& key) {
  if (n.kind != Node::Kind::scalar) fail_type(n, key, "a string");
  return n.text;
}

// ---------------------------------------------------------------------------
// The key table.

/// What a load accumulates before it becomes a ScenarioConfig.
struct State {
  ScenarioConfig cfg;
  RobotParams<double> plant_robot;  ///< plant.robot.* (only the keys given count)
  double mass_scale = 1, inertia_scale = 1;
  std::string csv;                              ///< trajectory.csv as written
  std::string weights;                          ///< controller.direct_model.weights as written
  std::map<std::string, std::string> choices;   ///< value of every choice key given
  std::map<std::string, Origin> seen;           ///< every key and section given → where
};

using Setter = std::function<void(State&, const Node&, const std::string& path)>;
using Shower = std::function<std::string(State&)>;

struct Key {
  std::string path, type, unit, range, description;
  Setter set;
  Shower show_default;
  std::string default_text;  ///< when not shown from the default State
  std::string when_key;      ///< the key only applies when this choice key ...
  std::vector<std::string> when_values;  ///< ... has one of these values
  bool required = false;
  bool doc_only = false;  ///< documented, handled outside the table walk (the `robot:` path)

  Key& only_when(std::string key, std::vector<std::string> values) {
    when_key = std::move(key);
    when_values = std::move(values);
    return *this;
  }
  Key& is_required() {
    required = true;
    return *this;
  }
  Key& default_is(std::string text) {
    default_text = std::move(text);
    return *this;
  }
};

// One helper per kind of value. Each takes an accessor lambda that returns a
// reference into State: the setter writes through it and the default is read
// through it from a default-constructed State (so defaults are the structs').

template <class Ref>
Key number(std::string path, std::string unit, const Check& c, std::string description, Ref ref) {
  Key k{path, "number", unit, c.text, std::move(description), {}, {}, {}, {}, {}, false, false};
  k.set = [ref, c, unit](State& s, const Node& n, const std::string& p) { ref(s) = get_number(n, p, c, unit); };
  k.show_default = [ref](State& s) { return format_number(ref(s)); };
  return k;
}

template <class Ref>
Key integer(std::string path, std::string unit, const Check& c, std::string description, Ref ref) {
  Key k{path, "integer", unit, c.text, std::move(description), {}, {}, {}, {}, {}, false, false};
  k.set = [ref, c, unit](State& s, const Node& n, const std::string& p) {
    ref(s) = static_cast<std::remove_reference_t<decltype(ref(s))>>(get_integer(n, p, c, unit));
  };
  k.show_default = [ref](State& s) { return std::to_string(ref(s)); };
  return k;
}

template <class Ref>
Key boolean(std::string path, std::string description, Ref ref) {
  Key k{path, "bool", "", "", std::move(description), {}, {}, {}, {}, {}, false, false};
  k.set = [ref](State& s, const Node& n, const std::string& p) {
    bool b = false;
    if (!parse_bool(n, &b)) fail_type(n, p, "true or false");
    ref(s) = b;
  };
  k.show_default = [ref](State& s) { return ref(s) ? std::string("true") : std::string("false"); };
  return k;
}

template <class Ref>
Key string_key(std::string path, std::string description, Ref ref) {
  Key k{path, "string", "", "", std::move(description), {}, {}, {}, {}, {}, false, false};
  k.set = [ref](State& s, const Node& n, const std::string& p) { ref(s) = get_string(n, p); };
  k.show_default = [ref](State& s) { return ref(s); };
  return k;
}

/// One of a fixed set of names; `apply` turns the name into the config.
Key choice(std::string path, std::vector<std::string> values, std::string description,
           std::function<void(State&, const std::string&)> apply, std::string default_value) {
  Key k{path, join(values, "|"), "", "", std::move(description), {}, {}, {}, {}, {}, false, false};
  k.set = [values, apply](State& s, const Node& n, const std::string& p) {
    const std::string expected = "one of " + join(values, ", ");
    if (n.kind != Node::Kind::scalar) fail_type(n, p, expected);
    if (std::find(values.begin(), values.end(), n.text) == values.end())
      fail(n.at, p, p + " = " + shown(n) + ": expected " + expected);
    apply(s, n.text);
    s.choices[p] = n.text;
  };
  k.default_text = std::move(default_value);
  return k;
}

std::string format_vector(const double* v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + format_number(v[i]);
  return s + "]";
}

template <int N, class Ref>
Key fixed_list(std::string path, std::vector<std::string> units, const Check& c, std::string description, Ref ref) {
  Key k{path, "list of " + std::to_string(N) + " numbers", join(units, ", "), c.text, std::move(description),
        {}, {}, {}, {}, {}, false, false};
  k.set = [ref, c, units](State& s, const Node& n, const std::string& p) { ref(s) = get_vector<N>(n, p, p, c, units); };
  k.show_default = [ref](State& s) { return format_vector(ref(s).data(), N); };
  return k;
}

template <class Ref>
Key wheel_pair(std::string path, std::string unit, const Check& c, std::string description, Ref ref) {
  Key k{path, "number or [right, left]", unit, c.text, std::move(description), {}, {}, {}, {}, {}, false, false};
  k.set = [ref, c, unit](State& s, const Node& n, const std::string& p) { ref(s) = get_pair(n, p, c, unit); };
  k.show_default = [ref](State& s) {
    const Vec2<double> v = ref(s);
    return v[0] == v[1] ? format_number(v[0]) : format_vector(v.data(), 2);
  };
  return k;
}

/// Any other kind: a hand-written setter and a default in words.
Key custom(std::string path, std::string type, std::string unit, std::string range, std::string description,
           Setter set, std::string default_text) {
  Key k{path, type, unit, range, std::move(description), std::move(set), {}, std::move(default_text),
        {}, {}, false, false};
  return k;
}

/// Waypoint rows must have strictly increasing times. `where(i)` and
/// `name(i)` locate and name row i in messages.
void check_increasing_times(const std::vector<Waypoint<double>>& w, const std::function<Origin(std::size_t)>& where,
                            const std::function<std::string(std::size_t)>& name, const std::string& key) {
  for (std::size_t i = 1; i < w.size(); ++i)
    if (!(w[i].t > w[i - 1].t))
      fail(where(i), key,
           name(i) + ": t = " + format_number(w[i].t) + " s is not after the previous row's t = " +
               format_number(w[i - 1].t) + " s (times must increase strictly)");
}

struct RobotKey {
  const char* name;
  double RobotParams<double>::*member;
  const char* unit;
  const Check* check;
  const char* description;
  enum Scale { none, mass, inertia } scale;
};

const std::vector<RobotKey>& robot_keys() {
  static const std::vector<RobotKey> k = {
      {"chassis_mass", &RobotParams<double>::chassis_mass, "kg", &kPositive, "m_c, chassis mass", RobotKey::mass},
      {"chassis_inertia", &RobotParams<double>::chassis_inertia, "kg m^2", &kPositive,
       "I_c, chassis yaw inertia about its centre of mass", RobotKey::inertia},
      {"wheel_mass", &RobotParams<double>::wheel_mass, "kg", &kPositive, "m_w, mass of each wheel", RobotKey::mass},
      {"wheel_spin_inertia", &RobotParams<double>::wheel_spin_inertia, "kg m^2", &kPositive,
       "I_w, wheel inertia about its axle (<= 2 I_m and <= m_w R^2)", RobotKey::inertia},
      {"wheel_diameter_inertia", &RobotParams<double>::wheel_diameter_inertia, "kg m^2", &kPositive,
       "I_m, wheel inertia about a diameter", RobotKey::inertia},
      {"wheel_radius", &RobotParams<double>::wheel_radius, "m", &kPositive, "R, wheel radius", RobotKey::none},
      {"half_track", &RobotParams<double>::half_track, "m", &kPositive, "L, wheel-to-centre distance",
       RobotKey::none},
      {"com_offset", &RobotParams<double>::com_offset, "m", &kFinite,
       "d, centre of mass ahead of the axle midpoint", RobotKey::none},
      {"com_height", &RobotParams<double>::com_height, "m", &kFinite,
       "h, chassis centre of mass above the wheel axle (> -wheel_radius; tipping limits, physics engine)",
       RobotKey::none},
      {"caster_offset", &RobotParams<double>::caster_offset, "m", &kFinite,
       "c, caster contact ahead (+) or behind (-) the axle midpoint (non-zero; tipping limits, physics engine)",
       RobotKey::none},
      {"friction_coefficient", &RobotParams<double>::friction_coefficient, "", &kPositive,
       "mu, wheel-floor friction coefficient the traction limit assumes (controller.limits.physical; "
       "MuJoCo reads mujoco.floor_friction)",
       RobotKey::none},
  };
  return k;
}

const std::vector<std::string> kTrajectoryTypes = {"linear", "sinusoidal", "rectangular", "circular", "waypoints"};

std::vector<Key> build_key_table() {
  using TT = TrajectoryConfig::Type;
  using Interp = WaypointTrajectory<double>::Interpolation;
  const std::string traj = "trajectory.type";
  // HOW TO ADD A KEY: append one line in the section it belongs to, e.g.
  //   number("controller.adaptive.eta_y", "", kNonNegative, "learning rate of K_y",
  //          [](State& s) -> double& { return s.cfg.controller.adaptive.eta[1]; }),
  // with `.only_when("controller.type", {"adaptive-exact"})` if it only
  // applies to some controllers. Sections (maps) follow from the dotted
  // paths; parsing, range checks, --set, unknown-key suggestions,
  // `backstep keys` and the default shown all come from that one line.
  // Helpers: number, integer, boolean, string_key, choice, fixed_list<N>, wheel_pair,
  // custom; checks: kFinite, kPositive, kNonNegative, kPositiveOrInf, ...
  std::vector<Key> t = {
      string_key("name", "run name shown in outputs", [](State& s) -> std::string& { return s.cfg.name; })
          .default_is("the file name without .yaml"),
      number("duration", "s", kPositive, "simulated time, at least one control period",
             [](State& s) -> double& { return s.cfg.duration; })
          .is_required(),
      fixed_list<3>("initial_pose", {"m", "m", "rad"}, kFinite, "robot start pose [x, y, theta] (point A)",
                [](State& s) -> Vec3<double>& { return s.cfg.initial_pose; }),
      fixed_list<2>("initial_velocity", {"m/s", "rad/s"}, kFinite, "robot start body velocity [v, omega]",
                [](State& s) -> Vec2<double>& { return s.cfg.initial_velocity; }),
      custom("robot", "path or map", "", "", "the controller's nominal robot: a robot file (relative to this file; "
             "it holds a top-level robot: map) or an inline map of robot.* keys", {}, "the default robot"),
      // (robot.* and plant.robot.* keys are appended from robot_keys() below)

      number("simulation.control_period", "s", kPositive, "control period T",
             [](State& s) -> double& { return s.cfg.control_period; }),
      integer("simulation.substeps", "", kSubsteps, "RK4 steps of the plant per control period",
              [](State& s) -> int& { return s.cfg.substeps; }),

      choice(traj, kTrajectoryTypes, "shape of the reference",
             [](State& s, const std::string& v) {
               s.cfg.trajectory.type = v == "linear"        ? TT::linear
                                       : v == "sinusoidal"  ? TT::sinusoidal
                                       : v == "rectangular" ? TT::rectangular
                                       : v == "circular"    ? TT::circular
                                                            : TT::waypoints;
             },
             "")
          .is_required(),
      fixed_list<2>("trajectory.start", {"m", "m"}, kFinite, "start point [x, y]",
                [](State& s) -> Vec2<double>& { return s.cfg.trajectory.start; })
          .only_when(traj, {"linear", "sinusoidal"}),
      number("trajectory.heading", "rad", kFinite, "direction of travel",
             [](State& s) -> double& { return s.cfg.trajectory.heading; })
          .only_when(traj, {"linear"}),
      number("trajectory.speed", "m/s", kNonZero,
             "reference speed along the path; negative: driven backwards (the robot faces the heading, travels away)",
             [](State& s) -> double& { return s.cfg.trajectory.speed; })
          .only_when(traj, {"linear", "rectangular", "circular"}),
      number("trajectory.forward_speed", "m/s", kPositive, "u in x_r = x0 + u t",
             [](State& s) -> double& { return s.cfg.trajectory.forward_speed; })
          .only_when(traj, {"sinusoidal"}),
      number("trajectory.amplitude", "m", kFinite, "A in y_r = y0 + A sin(w t)",
             [](State& s) -> double& { return s.cfg.trajectory.amplitude; })
          .only_when(traj, {"sinusoidal"}),
      number("trajectory.angular_frequency", "rad/s", kNonNegative, "w in y_r = y0 + A sin(w t)",
             [](State& s) -> double& { return s.cfg.trajectory.angular_frequency; })
          .only_when(traj, {"sinusoidal"}),
      custom("trajectory.corners", "list of [x, y]", "m", "finite, >= 2 corners, consecutive corners distinct",
             "polygon corners, visited in order at trajectory.speed from t = 0",
             [](State& s, const Node& n, const std::string& p) {
               const auto corners = get_rows<2>(n, p, {"m", "m"}, 2, "[x, y]");
               for (std::size_t i = 1; i < corners.size(); ++i)
                 if (corners[i] == corners[i - 1])
                   fail(n.seq[i].at, p, p + "[" + std::to_string(i) + "]: the same point as " + p + "[" +
                                            std::to_string(i - 1) + "] (consecutive corners must differ)");
               s.cfg.trajectory.corners.clear();
               for (const auto& c : corners) s.cfg.trajectory.corners.push_back(c);
             },
             "[[0, 0], [4, 0], [4, 3], [0, 3]]")
          .only_when(traj, {"rectangular"}),
      boolean("trajectory.closed", "return from the last corner to the first",
              [](State& s) -> bool& { return s.cfg.trajectory.closed; })
          .only_when(traj, {"rectangular"}),
      fixed_list<2>("trajectory.centre", {"m", "m"}, kFinite, "circle centre [x, y]",
                [](State& s) -> Vec2<double>& { return s.cfg.trajectory.centre; })
          .only_when(traj, {"circular"}),
      number("trajectory.radius", "m", kPositive, "circle radius",
             [](State& s) -> double& { return s.cfg.trajectory.radius; })
          .only_when(traj, {"circular"}),
      number("trajectory.start_angle", "rad", kFinite, "polar angle of the start point about the centre",
             [](State& s) -> double& { return s.cfg.trajectory.start_angle; })
          .only_when(traj, {"circular"}),
      integer("trajectory.direction", "", kDirection, "sense of travel round the circle",
              [](State& s) -> int& { return s.cfg.trajectory.direction; })
          .only_when(traj, {"circular"}),
      custom("trajectory.points", "list of [t, x, y]", "s, m, m", "finite, >= 2 rows, t strictly increasing",
             "timed waypoints (or trajectory.csv)",
             [](State& s, const Node& n, const std::string& p) {
               const auto rows = get_rows<3>(n, p, {"s", "m", "m"}, 2, "[t, x, y]");
               s.cfg.trajectory.waypoints.clear();
               for (const auto& r : rows) s.cfg.trajectory.waypoints.push_back({r[0], r[1], r[2]});
               check_increasing_times(
                   s.cfg.trajectory.waypoints, [&n](std::size_t i) { return n.seq[i].at; },
                   [&p](std::size_t i) { return p + "[" + std::to_string(i) + "]"; }, p);
             },
             "none")
          .only_when(traj, {"waypoints"}),
      custom("trajectory.csv", "path", "", "a readable CSV file",
             "waypoints file, relative to this file: a header line t,x,y then one row per waypoint [s, m, m]",
             [](State& s, const Node& n, const std::string& p) { s.csv = get_string(n, p); }, "none")
          .only_when(traj, {"waypoints"}),
      choice("trajectory.interpolation", {"linear", "cubic"},
             "between waypoints: linear (heading jumps) or cubic (C1 Catmull-Rom spline)",
             [](State& s, const std::string& v) {
               s.cfg.trajectory.interpolation = v == "linear" ? Interp::linear : Interp::cubic;
             },
             "cubic")
          .only_when(traj, {"waypoints"}),
      choice("trajectory.motion", {"forward", "reverse", "auto"},
             "which way the robot faces: forward, reverse, or auto (backwards between cusps, where the direction "
             "of travel turns by more than 90 degrees: the heading stays continuous and a cubic path stops there)",
             [](State& s, const std::string& v) {
               s.cfg.trajectory.motion = v == "forward" ? Motion::forward
                                         : v == "reverse" ? Motion::reverse
                                                          : Motion::autodetect;
             },
             "forward")
          .only_when(traj, {"waypoints"}),

      // plant.robot.* appended below
      number("plant.mass_scale", "", kPositive, "multiplies the plant's chassis_mass and wheel_mass (after plant.robot)",
             [](State& s) -> double& { return s.mass_scale; }),
      number("plant.inertia_scale", "", kPositive,
             "multiplies the plant's chassis_inertia, wheel_spin_inertia and wheel_diameter_inertia",
             [](State& s) -> double& { return s.inertia_scale; }),
      number("plant.friction.viscous", "N m s/rad", kNonNegative, "b_w, viscous friction torque per wheel",
             [](State& s) -> double& { return s.cfg.plant.friction.viscous; }),
      wheel_pair("plant.disturbance.bias", "N m", kFinite, "constant disturbance torque per wheel",
                 [](State& s) -> Vec2<double>& { return s.cfg.plant.disturbance.bias; }),
      wheel_pair("plant.disturbance.amplitude", "N m", kNonNegative, "sinusoidal disturbance amplitude per wheel",
                 [](State& s) -> Vec2<double>& { return s.cfg.plant.disturbance.amplitude; }),
      number("plant.disturbance.frequency", "Hz", kNonNegative, "disturbance frequency f",
             [](State& s) -> double& { return s.cfg.plant.disturbance.frequency; }),
      wheel_pair("plant.disturbance.phase", "rad", kFinite, "disturbance phase per wheel",
                 [](State& s) -> Vec2<double>& { return s.cfg.plant.disturbance.phase; }),
      wheel_pair("plant.disturbance.noise", "N m", kNonNegative,
                 "sigma of Gaussian torque noise per wheel, a new sample each control period (held over it)",
                 [](State& s) -> Vec2<double>& { return s.cfg.plant.disturbance.noise; }),
      integer("plant.disturbance.noise_seed", "", kNonNegative, "seed of the torque noise",
              [](State& s) -> std::uint64_t& { return s.cfg.plant.disturbance.noise_seed; }),
      number("plant.disturbance.step_time", "s", kFinite, "start of a torque step (a push)",
             [](State& s) -> double& { return s.cfg.plant.disturbance.step_time; }),
      number("plant.disturbance.step_duration", "s", kNonNegative, "length of the torque step; 0 = none",
             [](State& s) -> double& { return s.cfg.plant.disturbance.step_duration; }),
      wheel_pair("plant.disturbance.step_torque", "N m", kFinite, "torque of the step per wheel",
                 [](State& s) -> Vec2<double>& { return s.cfg.plant.disturbance.step_torque; }),
      number("plant.actuator.time_constant", "s", kNonNegative,
             "first-order lag from commanded to applied torque (a current loop); 0 = none",
             [](State& s) -> double& { return s.cfg.plant.actuator.time_constant; }),
      number("plant.actuator.stall_torque", "N m", kPositiveOrInf,
             "DC motor torque at zero speed: |tau| <= stall_torque (1 - |wheel speed| / no_load_speed) when driving",
             [](State& s) -> double& { return s.cfg.plant.actuator.stall_torque; }),
      number("plant.actuator.no_load_speed", "rad/s", kPositiveOrInf,
             "wheel speed at which the motor's driving torque falls to zero (back-EMF = supply)",
             [](State& s) -> double& { return s.cfg.plant.actuator.no_load_speed; }),

      // What the controller sees (sensors.hpp); all off by default.
      choice("sensors.feedback", {"truth", "odometry"},
             "the pose the controller gets: the true one, or dead reckoning from the wheel encoders",
             [](State& s, const std::string& v) {
               s.cfg.sensors.feedback = v == "odometry" ? Feedback::odometry : Feedback::truth;
             },
             "truth"),
      integer("sensors.encoder_ticks_per_rev", "", kNonNegative,
              "encoder resolution: wheel angles quantised, velocity from tick differences; 0 = exact",
              [](State& s) -> int& { return s.cfg.sensors.encoder_ticks_per_rev; }),
      fixed_list<3>("sensors.pose_noise", {"m", "m", "rad"}, kNonNegative, "Gaussian noise [sigma_x, sigma_y, sigma_theta]",
                    [](State& s) -> Vec3<double>& { return s.cfg.sensors.pose_noise; }),
      fixed_list<2>("sensors.velocity_noise", {"m/s", "rad/s"}, kNonNegative, "Gaussian noise [sigma_v, sigma_omega]",
                    [](State& s) -> Vec2<double>& { return s.cfg.sensors.velocity_noise; }),
      number("sensors.delay", "s", kNonNegative,
             "the controller gets at t the measurement of t - delay (a whole number of control periods)",
             [](State& s) -> double& { return s.cfg.sensors.delay; }),
      number("sensors.dropout", "", kUnitInterval, "probability per period that a measurement is lost (NaN)",
             [](State& s) -> double& { return s.cfg.sensors.dropout; }),
      fixed_list<2>("sensors.blackout", {"s", "s"}, kNotNan,
                    "[t_start, t_end): every measurement in it is lost; [.inf, .inf] = none",
                    [](State& s) -> Vec2<double>& { return s.cfg.sensors.blackout; }),
      integer("sensors.seed", "", kNonNegative, "seed of the sensor noise and the dropouts",
              [](State& s) -> std::uint64_t& { return s.cfg.sensors.seed; }),

      choice("controller.type", controller_types(), "the controller (the CLI's --controller overrides it)",
             [](State& s, const std::string& v) { s.cfg.controller.type = v; }, ControllerConfig{}.type),
      number("controller.gains.k_x", "1/s", kPositive, "K_x, longitudinal gain",
             [](State& s) -> double& { return s.cfg.controller.backstepping.gains.k_x; }),
      number("controller.gains.k_y", "1/m^2", kPositive, "K_y, lateral gain",
             [](State& s) -> double& { return s.cfg.controller.backstepping.gains.k_y; }),
      number("controller.gains.k_theta", "1/m", kPositive, "K_theta, heading gain (critical damping: K_theta^2 = 4 K_y)",
             [](State& s) -> double& { return s.cfg.controller.backstepping.gains.k_theta; }),
      number("controller.limits.v_max", "m/s", kPositiveOrInf, "|v_c| limit",
             [](State& s) -> double& { return s.cfg.controller.backstepping.limits.v_max; }),
      number("controller.limits.omega_max", "rad/s", kPositiveOrInf, "|omega_c| limit",
             [](State& s) -> double& { return s.cfg.controller.backstepping.limits.omega_max; }),
      number("controller.limits.accel_max", "m/s^2", kPositiveOrInf, "|dv_c/dt| limit",
             [](State& s) -> double& { return s.cfg.controller.backstepping.limits.accel_max; }),
      number("controller.limits.alpha_max", "rad/s^2", kPositiveOrInf, "|domega_c/dt| limit",
             [](State& s) -> double& { return s.cfg.controller.backstepping.limits.alpha_max; }),
      number("controller.limits.jerk_max", "m/s^3", kPositiveOrInf, "|d^2v_c/dt^2| limit (.inf: none)",
             [](State& s) -> double& { return s.cfg.controller.backstepping.limits.jerk_max; }),
      number("controller.limits.angular_jerk_max", "rad/s^3", kPositiveOrInf, "|d^2omega_c/dt^2| limit (.inf: none)",
             [](State& s) -> double& { return s.cfg.controller.backstepping.limits.angular_jerk_max; }),
      number("controller.posture.k_rho", "1/s", kPositive,
             "k_rho of the posture law at rest (Aicardi et al. 1995): v_c = k_rho rho cos alpha",
             [](State& s) -> double& { return s.cfg.controller.backstepping.posture.k_rho; }),
      number("controller.posture.k_alpha", "1/s", kPositive, "k_alpha of the posture law: turning towards the goal",
             [](State& s) -> double& { return s.cfg.controller.backstepping.posture.k_alpha; }),
      number("controller.posture.k_psi", "", kPositive, "h of the posture law: weight of the approach direction psi",
             [](State& s) -> double& { return s.cfg.controller.backstepping.posture.k_psi; }),
      number("controller.posture.position_tolerance", "m", kPositive,
             "at rest, the goal is reached within this distance (and the heading tolerance): zero command until "
             "the error leaves twice the tolerance",
             [](State& s) -> double& { return s.cfg.controller.backstepping.posture.position_tolerance; }),
      number("controller.posture.heading_tolerance", "rad", kPositive, "heading part of the goal tolerance",
             [](State& s) -> double& { return s.cfg.controller.backstepping.posture.heading_tolerance; }),
      number("controller.watchdog.timeout", "s", kPositiveOrInf,
             "with no valid measurement for this long, brake to rest at accel_max and alpha_max, then hold; "
             ".inf = off (a missing measurement gives zero torque)",
             [](State& s) -> double& { return s.cfg.controller.watchdog_timeout; }),
      number("controller.latency_compensation.delay", "s", kNonNegative,
             "predict the measured pose this far forward from the controller's own commands (set it to "
             "sensors.delay); 0 = off",
             [](State& s) -> double& { return s.cfg.controller.latency_compensation.delay; }),
      choice("controller.latency_compensation.predictor", {"model", "commands"},
             "model: velocity through the nominal dynamics from the torques output, pose along its arcs; "
             "commands: pose along the commands' arcs, velocity as measured",
             [](State& s, const std::string& v) {
               s.cfg.controller.latency_compensation.predictor =
                   v == "commands" ? LatencyPredictor::commands : LatencyPredictor::model;
             },
             "model"),
      number("controller.latency_compensation.correction_time_constant", "s", kNonNegative,
             "low-pass time constant of the model predictor's error correction (0 = unfiltered)",
             [](State& s) -> double& { return s.cfg.controller.latency_compensation.correction_time_constant; }),
      number("controller.pose_filter.time_constant", "s", kNonNegative,
             "complementary filter of the measured pose: dead-reckoned with the measured velocity, pulled to the "
             "fix with gain dt/(tau + dt) (averages pose noise without lag); 0 = off",
             [](State& s) -> double& { return s.cfg.controller.pose_filter.time_constant; }),
      boolean("controller.limits.physical",
              "clip the summed wheel torque and dv_c/dt to what keeps the caster and wheels on the floor and the "
              "wheels from slipping (robot.com_height, caster_offset, friction_coefficient)",
              [](State& s) -> bool& { return s.cfg.controller.backstepping.physical.enabled; }),
      wheel_pair("controller.wheel_pd.kp", "N m s/rad", kPositive, "K_P of the wheel-speed loop",
                 [](State& s) -> Vec2<double>& { return s.cfg.controller.backstepping.wheel_pd.kp; }),
      wheel_pair("controller.wheel_pd.kd", "N m s^2/rad", kNonNegative, "K_D of the wheel-speed loop",
                 [](State& s) -> Vec2<double>& { return s.cfg.controller.backstepping.wheel_pd.kd; }),
      wheel_pair("controller.wheel_pd.ki", "N m/rad", kNonNegative,
                 "K_I of the wheel-speed loop (0: the PD loop; anti-windup by conditional integration)",
                 [](State& s) -> Vec2<double>& { return s.cfg.controller.backstepping.wheel_pd.ki; }),
      number("controller.wheel_pd.derivative_filter", "s", kNonNegative,
             "T_f, low-pass time constant of the derivative (0 = unfiltered)",
             [](State& s) -> double& { return s.cfg.controller.backstepping.wheel_pd.derivative_filter; }),
      number("controller.wheel_pd.torque_max", "N m", kPositive, "per-wheel |torque| limit",
             [](State& s) -> double& { return s.cfg.controller.backstepping.wheel_pd.torque_max; }),
      boolean("controller.wheel_pd.curvature_keeping", "scale both torques together when one saturates",
              [](State& s) -> bool& { return s.cfg.controller.backstepping.wheel_pd.curvature_keeping; }),

      // The gain tuner (adaptive-exact, adaptive-nn): docs/theory.md section 7.
      fixed_list<3>("controller.adaptive.cost_weights", {"-", "-", "-"}, kNonNegative,
                    "[gamma_x, gamma_y, gamma_theta] of J = 1/2 e^T Gamma e",
                    [](State& s) -> Vec3<double>& { return s.cfg.controller.adaptive.cost_weights; }),
      choice("controller.adaptive.gradient", {"full", "paper"},
             "full: with the dT_e/dtheta term (docs/theory.md 7.2); paper: the paper's eq. 27",
             [](State& s, const std::string& v) {
               s.cfg.controller.adaptive.gradient = v == "paper" ? GradientForm::paper : GradientForm::full;
             },
             "full"),
      number("controller.adaptive.learning_rate.k_x", "", kNonNegative,
             "eta of k_x for adaptive-exact: Delta k_x = -eta dJ/dk_x per period",
             [](State& s) -> double& { return s.cfg.controller.adaptive.learning_rate[0]; }),
      number("controller.adaptive_nn.learning_rate.k_x", "", kNonNegative,
             "eta of k_x for adaptive-nn (its G is the plant's one-period response, smaller)",
             [](State& s) -> double& { return s.cfg.controller.nn_learning_rate[0]; }),
      boolean("controller.adaptive.adapt.k_x", "whether k_x adapts (k_x frozen by default, as in the paper)",
              [](State& s) -> bool& { return s.cfg.controller.adaptive.adapt[0]; }),
      number("controller.adaptive.k_min.k_x", "1/s", kPositive, "lower bound of the projection (> 0 for stability)",
             [](State& s) -> double& { return s.cfg.controller.adaptive.k_min[0]; }),
      number("controller.adaptive.k_max.k_x", "1/s", kPositive, "upper bound of the projection (> k_min)",
             [](State& s) -> double& { return s.cfg.controller.adaptive.k_max[0]; }),
      number("controller.adaptive.learning_rate.k_y", "", kNonNegative,
             "eta of k_y for adaptive-exact: Delta k_y = -eta dJ/dk_y per period",
             [](State& s) -> double& { return s.cfg.controller.adaptive.learning_rate[1]; }),
      number("controller.adaptive_nn.learning_rate.k_y", "", kNonNegative,
             "eta of k_y for adaptive-nn (its G is the plant's one-period response, smaller)",
             [](State& s) -> double& { return s.cfg.controller.nn_learning_rate[1]; }),
      boolean("controller.adaptive.adapt.k_y", "whether k_y adapts (k_x frozen by default, as in the paper)",
              [](State& s) -> bool& { return s.cfg.controller.adaptive.adapt[1]; }),
      number("controller.adaptive.k_min.k_y", "1/m^2", kPositive, "lower bound of the projection (> 0 for stability)",
             [](State& s) -> double& { return s.cfg.controller.adaptive.k_min[1]; }),
      number("controller.adaptive.k_max.k_y", "1/m^2", kPositive, "upper bound of the projection (> k_min)",
             [](State& s) -> double& { return s.cfg.controller.adaptive.k_max[1]; }),
      number("controller.adaptive.learning_rate.k_theta", "", kNonNegative,
             "eta of k_theta for adaptive-exact: Delta k_theta = -eta dJ/dk_theta per period",
             [](State& s) -> double& { return s.cfg.controller.adaptive.learning_rate[2]; }),
      number("controller.adaptive_nn.learning_rate.k_theta", "", kNonNegative,
             "eta of k_theta for adaptive-nn (its G is the plant's one-period response, smaller)",
             [](State& s) -> double& { return s.cfg.controller.nn_learning_rate[2]; }),
      boolean("controller.adaptive.adapt.k_theta", "whether k_theta adapts (k_x frozen by default, as in the paper)",
              [](State& s) -> bool& { return s.cfg.controller.adaptive.adapt[2]; }),
      number("controller.adaptive.k_min.k_theta", "1/m", kPositive, "lower bound of the projection (> 0 for stability)",
             [](State& s) -> double& { return s.cfg.controller.adaptive.k_min[2]; }),
      number("controller.adaptive.k_max.k_theta", "1/m", kPositive, "upper bound of the projection (> k_min)",
             [](State& s) -> double& { return s.cfg.controller.adaptive.k_max[2]; }),
      number("controller.adaptive.gradient_scale", "", kNonNegative,
             "g_0: soft normalisation, gradient / (1 + |gradient| / g_0); 0 = off",
             [](State& s) -> double& { return s.cfg.controller.adaptive.gradient_scale; }),
      number("controller.adaptive.leakage", "1/s", kNonNegative, "sigma: pull towards the initial gains; 0 = off",
             [](State& s) -> double& { return s.cfg.controller.adaptive.leakage; }),
      fixed_list<2>("controller.adaptive.dead_zone", {"m", "rad"}, kNonNegative,
                    "[delta_pos, delta_theta]: no adaptation while the error is within about the noise; "
                    "scale max(0, 1 - 1/rho), rho = |(e_pos/delta_pos, e_theta/delta_theta)|; 0 = off",
                    [](State& s) -> Vec2<double>& { return s.cfg.controller.adaptive.dead_zone; }),
      choice("controller.adaptive.limited_command", {"zero", "secant"},
             "dv_c/dgains of a clipped command: zero (the local derivative) or the secant's share of the change "
             "the limit let through (robust to noise that makes a rate limit chatter)",
             [](State& s, const std::string& v) {
               s.cfg.controller.adaptive.limited_command =
                   v == "secant" ? LimitedCommandSensitivity::secant : LimitedCommandSensitivity::zero;
             },
             "zero"),
      choice("controller.adaptive.normalisation", {"none", "cost"},
             "scaling of the gradient step: none (the paper's) or cost (G scaled to the kinematic one's size, the "
             "gradient divided by eps^2 + |e|^2: one learning rate for every path and both adaptive controllers)",
             [](State& s, const std::string& v) {
               s.cfg.controller.adaptive.normalisation = v == "cost" ? StepNormalisation::cost : StepNormalisation::none;
             },
             "none"),
      number("controller.adaptive.normalisation_scale", "m", kPositive,
             "eps of the cost normalisation: below this error the step shrinks with the error's square",
             [](State& s) -> double& { return s.cfg.controller.adaptive.normalisation_scale; }),
      number("controller.adaptive.min_damping", "", kNonNegative,
             "zeta_min: keep k_theta >= 2 zeta_min sqrt(k_y) (lateral mode damped); 0 = off",
             [](State& s) -> double& { return s.cfg.controller.adaptive.min_damping; }),

      // The direct model of adaptive-nn: docs/theory.md sections 8.2 and 9.
      number("controller.direct_model.learning_rate", "", kPositive, "online SGD step of the network",
             [](State& s) -> double& { return s.cfg.controller.direct_model.training.learning_rate; }),
      number("controller.direct_model.momentum", "", kNonNegative, "SGD momentum beta in [0, 1)",
             [](State& s) -> double& { return s.cfg.controller.direct_model.training.momentum; }),
      number("controller.direct_model.weight_decay", "", kNonNegative, "L2 weight decay lambda",
             [](State& s) -> double& { return s.cfg.controller.direct_model.training.weight_decay; }),
      number("controller.direct_model.gradient_clip", "", kNonNegative, "max gradient norm; 0 = off",
             [](State& s) -> double& { return s.cfg.controller.direct_model.training.gradient_clip; }),
      integer("controller.direct_model.seed", "", kNonNegative, "weight initialisation seed",
              [](State& s) -> std::uint64_t& { return s.cfg.controller.direct_model.seed; }),
      number("controller.direct_model.init_scale", "", kNonNegative, "initial weights uniform +-scale; 0 = 1/sqrt(fan_in)",
             [](State& s) -> double& { return s.cfg.controller.direct_model.init_scale; }),
      number("controller.direct_model.speed_scale", "m/s", kPositive, "v_s, normalisation of v_c and v",
             [](State& s) -> double& { return s.cfg.controller.direct_model.speed_scale; }),
      number("controller.direct_model.turn_scale", "rad/s", kPositive, "omega_s, normalisation of omega_c and omega",
             [](State& s) -> double& { return s.cfg.controller.direct_model.turn_scale; }),
      boolean("controller.direct_model.online", "train the network every control period",
              [](State& s) -> bool& { return s.cfg.controller.direct_model.online; }),
      integer("controller.direct_model.warmup_periods", "", kNonNegative,
              "periods of online training before its Jacobian is used (not after pre-training)",
              [](State& s) -> int& { return s.cfg.controller.direct_model.warmup_periods; }),
      fixed_list<3>("controller.direct_model.dead_zone", {"m", "m", "rad"}, kNonNegative,
                    "[dx, dy, dtheta] of the one-period increment: online learning scaled by max(0, 1 - 1/rho), "
                    "rho = |prediction error / dead_zone|, so errors the size of the noise teach nothing; 0 = off",
                    [](State& s) -> Vec3<double>& { return s.cfg.controller.direct_model.dead_zone; }),
      custom("controller.direct_model.weights", "path", "", "a weights file of `backstep identify`",
             "start weights (SigmoidNet text format); when given, no pre-training",
             [](State& s, const Node& n, const std::string& p) { s.weights = get_string(n, p); }, "none"),
      boolean("controller.direct_model.pretrain.enabled",
              "without weights: identify the plant with an excitation run at construction",
              [](State& s) -> bool& { return s.cfg.controller.pretrain; }),
      number("controller.direct_model.pretrain.duration", "s", kPositive, "length of the excitation run",
             [](State& s) -> double& { return s.cfg.controller.excitation.duration; }),
      number("controller.direct_model.pretrain.speed_amplitude", "", kPositive, "a_v: v_c steps within +-a_v v_s",
             [](State& s) -> double& { return s.cfg.controller.excitation.speed_amplitude; }),
      number("controller.direct_model.pretrain.turn_amplitude", "", kPositive, "a_w: omega_c steps within +-a_w omega_s",
             [](State& s) -> double& { return s.cfg.controller.excitation.turn_amplitude; }),
      number("controller.direct_model.pretrain.hold_min", "s", kPositive, "shortest hold of an excitation step",
             [](State& s) -> double& { return s.cfg.controller.excitation.hold_min; }),
      number("controller.direct_model.pretrain.hold_max", "s", kPositive, "longest hold of an excitation step",
             [](State& s) -> double& { return s.cfg.controller.excitation.hold_max; }),
      integer("controller.direct_model.pretrain.seed", "", kNonNegative, "excitation and shuffling seed",
              [](State& s) -> std::uint64_t& { return s.cfg.controller.excitation.seed; }),
      integer("controller.direct_model.pretrain.epochs", "", kNonNegative, "SGD passes over the excitation data",
              [](State& s) -> int& { return s.cfg.controller.excitation.epochs; }),
      number("controller.direct_model.pretrain.learning_rate", "", kPositive, "offline SGD step",
             [](State& s) -> double& { return s.cfg.controller.excitation.learning_rate; }),

      // computed-torque (computed_torque.hpp): the nominal model's inverse dynamics.
      number("controller.computed_torque.k4_v", "1/s", kPositive,
             "K4 of v: decay rate of v_c - v on the exact model",
             [](State& s) -> double& { return s.cfg.controller.computed_torque.k4[0]; }),
      number("controller.computed_torque.k4_omega", "1/s", kPositive,
             "K4 of omega: decay rate of omega_c - omega on the exact model",
             [](State& s) -> double& { return s.cfg.controller.computed_torque.k4[1]; }),
      number("controller.computed_torque.model_viscous_friction", "N m s/rad", kNonNegative,
             "b_w the model assumes (0 = no friction modelled)",
             [](State& s) -> double& { return s.cfg.controller.computed_torque.model_viscous_friction; }),

      // nn-computed-torque (computed_torque.hpp): Fierro & Lewis' network, wheel space.
      wheel_pair("controller.nn_computed_torque.k4", "N m s/rad", kPositive,
                 "K_w on the wheel-speed error (the PD loop's K_P by default)",
                 [](State& s) -> Vec2<double>& { return s.cfg.controller.nn_computed_torque.k4; }),
      number("controller.nn_computed_torque.learning_rate_w", "N m/rad", kNonNegative,
             "f, F = f I: output-layer rate of the tuning law",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.tuning.f; }),
      number("controller.nn_computed_torque.learning_rate_v", "1/(N m rad)", kNonNegative,
             "g, G = g I: hidden-layer rate of the tuning law",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.tuning.g; }),
      number("controller.nn_computed_torque.kappa", "s/rad", kNonNegative, "kappa of the e-modification terms",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.tuning.kappa; }),
      number("controller.nn_computed_torque.w_max", "N m", kPositive, "projection bound on the Frobenius norm of W",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.tuning.w_max; }),
      number("controller.nn_computed_torque.v_max", "", kPositive, "projection bound on the Frobenius norm of V",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.tuning.v_max; }),
      number("controller.nn_computed_torque.k_z", "N m s/rad", kNonNegative,
             "K_z of the robust term gamma = -K_z (norm(Z) + Z_M) e_w",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.k_z; }),
      number("controller.nn_computed_torque.z_m", "", kNonNegative, "Z_M, assumed bound on the ideal weights' norm",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.z_m; }),
      number("controller.nn_computed_torque.speed_scale", "m/s", kPositive, "v_s, normalisation of v and v_c",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.speed_scale; }),
      number("controller.nn_computed_torque.turn_scale", "rad/s", kPositive, "omega_s, normalisation of omega and omega_c",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.turn_scale; }),
      number("controller.nn_computed_torque.accel_scale", "m/s^2", kPositive, "a_s, normalisation of dv_c/dt",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.accel_scale; }),
      number("controller.nn_computed_torque.alpha_scale", "rad/s^2", kPositive, "alpha_s, normalisation of domega_c/dt",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.alpha_scale; }),
      integer("controller.nn_computed_torque.seed", "", kNonNegative, "seed of the hidden weights' initialisation",
              [](State& s) -> std::uint64_t& { return s.cfg.controller.nn_computed_torque.seed; }),
      number("controller.nn_computed_torque.init_scale", "", kNonNegative,
             "hidden weights uniform +-scale at start (output weights start at 0); 0 = 1/sqrt(6)",
             [](State& s) -> double& { return s.cfg.controller.nn_computed_torque.init_scale; }),
      boolean("controller.nn_computed_torque.learn_when_saturated",
              "tune the weights also while a torque saturates (off: anti-windup)",
              [](State& s) -> bool& { return s.cfg.controller.nn_computed_torque.learn_when_saturated; }),

      // pure-pursuit (pure_pursuit.hpp): Regulated Pure Pursuit (Macenski et al. 2023, Nav2's defaults).
      number("controller.pure_pursuit.lookahead_time", "s", kNonNegative, "t_L: lookahead L = |v| t_L, clamped",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.lookahead_time; }),
      number("controller.pure_pursuit.min_lookahead_distance", "m", kPositive, "L_min",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.min_lookahead_distance; }),
      number("controller.pure_pursuit.max_lookahead_distance", "m", kPositive, "L_max (>= L_min)",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.max_lookahead_distance; }),
      number("controller.pure_pursuit.regulation_min_radius", "m", kNonNegative,
             "R_min: on tighter arcs the speed scales with R / R_min (0 = off)",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.regulation_min_radius; }),
      number("controller.pure_pursuit.regulation_min_speed", "m/s", kNonNegative,
             "the curvature regulation slows down to no less than this",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.regulation_min_speed; }),
      number("controller.pure_pursuit.approach_distance", "m", kNonNegative,
             "slow down within this path length of the end or a cusp (0 = off)",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.approach_distance; }),
      number("controller.pure_pursuit.approach_min_speed", "m/s", kNonNegative, "the approach slows down to no less than this",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.approach_min_speed; }),
      number("controller.pure_pursuit.goal_tolerance", "m", kNonNegative, "stop this close to the end or a cusp",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.goal_tolerance; }),
      boolean("controller.pure_pursuit.rotate_to_heading", "turn on the spot while the carrot is far off the heading",
              [](State& s) -> bool& { return s.cfg.controller.pure_pursuit.rotate_to_heading; }),
      number("controller.pure_pursuit.rotate_min_angle", "rad", kAngle, "bearing of the carrot that starts a turn on the spot",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.rotate_min_angle; }),
      number("controller.pure_pursuit.rotate_speed", "rad/s", kPositive, "turn rate on the spot",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.rotate_speed; }),
      number("controller.pure_pursuit.along_track_gain", "1/s", kNonNegative,
             "k_s: speed += k_s e_x keeps the reference's schedule (0 = a pure path follower)",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.along_track_gain; }),
      number("controller.pure_pursuit.path_horizon", "s", kPositive, "how far ahead the reference is sampled as the path",
             [](State& s) -> double& { return s.cfg.controller.pure_pursuit.path_horizon; }),
      integer("controller.pure_pursuit.path_samples", "", kPathSamples, "grid points of the path window (its cost)",
              [](State& s) -> int& { return s.cfg.controller.pure_pursuit.path_samples; }),

      // nmpc (nmpc_settings.hpp; solved in Python, bindings/python/backstep/nmpc.py).
      integer("controller.nmpc.horizon", "", kHorizon, "N, steps of the prediction horizon",
              [](State& s) -> int& { return s.cfg.controller.nmpc.horizon; }),
      number("controller.nmpc.step", "s", kPositive, "h, model step and re-solve interval (a multiple of the control period)",
             [](State& s) -> double& { return s.cfg.controller.nmpc.step; }),
      number("controller.nmpc.weights.position", "1/(m^2 s)", kNonNegative, "q_p on |p - p_r|^2",
             [](State& s) -> double& { return s.cfg.controller.nmpc.position_weight; }),
      number("controller.nmpc.weights.heading", "1/s", kNonNegative, "q_theta on 2 (1 - cos(theta - theta_r))",
             [](State& s) -> double& { return s.cfg.controller.nmpc.heading_weight; }),
      number("controller.nmpc.weights.speed", "s/m^2", kNonNegative, "r_v on (v - v_r)^2",
             [](State& s) -> double& { return s.cfg.controller.nmpc.speed_weight; }),
      number("controller.nmpc.weights.turn_rate", "s/rad^2", kNonNegative, "r_omega on (omega - omega_r)^2",
             [](State& s) -> double& { return s.cfg.controller.nmpc.turn_rate_weight; }),
      number("controller.nmpc.weights.acceleration", "s^3/m^2", kNonNegative, "r_a on ((v_k - v_k-1)/h)^2",
             [](State& s) -> double& { return s.cfg.controller.nmpc.acceleration_weight; }),
      number("controller.nmpc.weights.angular_acceleration", "s^3/rad^2", kNonNegative,
             "r_alpha on ((omega_k - omega_k-1)/h)^2",
             [](State& s) -> double& { return s.cfg.controller.nmpc.angular_acceleration_weight; }),
      number("controller.nmpc.weights.terminal", "s", kNonNegative, "w_N, extra weight of the last predicted state",
             [](State& s) -> double& { return s.cfg.controller.nmpc.terminal_weight; }),
      integer("controller.nmpc.max_iterations", "", kIterations,
              "IPOPT max_iter; a solve that stops there holds the last command",
              [](State& s) -> int& { return s.cfg.controller.nmpc.max_iterations; }),
      number("controller.nmpc.tolerance", "", kPositive, "IPOPT tol",
             [](State& s) -> double& { return s.cfg.controller.nmpc.tolerance; }),
      boolean("controller.nmpc.warm_start", "start each solve from the last solution, shifted",
              [](State& s) -> bool& { return s.cfg.controller.nmpc.warm_start; }),

      // The physics engine (backstep.mujoco, `python -m backstep mujoco`); the planar plant ignores these.
      number("mujoco.floor_friction", "", kPositive, "mu, sliding friction between the wheels and the floor",
             [](State& s) -> double& { return s.cfg.mujoco.floor_friction; }),
      number("mujoco.timestep", "s", kNonNegative,
             "the engine's step, a divisor of simulation.control_period; 0: the longest divisor <= 1 ms",
             [](State& s) -> double& { return s.cfg.mujoco.timestep; }),
      number("mujoco.payload.mass", "kg", kNonNegative, "a point mass fixed to the chassis (0 = none)",
             [](State& s) -> double& { return s.cfg.mujoco.payload_mass; }),
      fixed_list<3>("mujoco.payload.offset", {"m", "m", "m"}, kFinite,
                    "the payload's position from the axle midpoint A [forward, left, up]",
                    [](State& s) -> Vec3<double>& { return s.cfg.mujoco.payload_offset; }),
  };
  for (Key& k : t)
    if (k.path == "robot") k.doc_only = true;  // `robot:` is expanded before the walk

  // robot.* (the nominal model) and plant.robot.* (the simulated robot's
  // per-key overrides), one pair per robot parameter.
  std::vector<Key> robot, plant;
  for (const RobotKey& rk : robot_keys()) {
    const auto m = rk.member;
    Key k{std::string("robot.") + rk.name, "number", rk.unit, rk.check->text, rk.description, {}, {}, {},
          {}, {}, false, false};
    const Check c = *rk.check;
    const std::string unit = rk.unit;
    k.set = [m, c, unit](State& s, const Node& n, const std::string& p) { s.cfg.robot.*m = get_number(n, p, c, unit); };
    k.show_default = [m](State& s) { return format_number(s.cfg.robot.*m); };
    robot.push_back(k);
    Key pk = k;
    pk.path = std::string("plant.robot.") + rk.name;
    pk.description = std::string("the plant's ") + rk.name;
    pk.set = [m, c, unit](State& s, const Node& n, const std::string& p) {
      s.plant_robot.*m = get_number(n, p, c, unit);
    };
    pk.show_default = {};
    pk.default_text = std::string("robot.") + rk.name;
    plant.push_back(pk);
  }
  const auto at = [&t](const std::string& path) {
    return std::find_if(t.begin(), t.end(), [&](const Key& k) { return k.path == path; });
  };
  t.insert(at("simulation.control_period"), robot.begin(), robot.end());
  t.insert(at("plant.mass_scale"), plant.begin(), plant.end());
  return t;
}

const std::vector<Key>& key_table() {
  static const std::vector<Key> table = build_key_table();
  return table;
}

const Key* find_leaf(const std::string& path) {
  for (const Key& k : key_table())
    if (!k.doc_only && k.path == path) return &k;
  return nullptr;
}

/// A section is a proper prefix of a key path ("controller.gains").
bool is_section(const std::string& path) {
  const std::string prefix = path + ".";
  for (const Key& k : key_table())
    if (k.path.compare(0, prefix.size(), prefix) == 0) return true;
  return false;
}

/// The keys directly inside a section ("" = top level).
std::vector<std::string> section_children(const std::string& section) {
  std::vector<std::string> out;
  const std::string prefix = section.empty() ? "" : section + ".";
  for (const Key& k : key_table()) {
    if (k.path.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = k.path.substr(prefix.size());
    const std::string child = rest.substr(0, rest.find('.'));
    if (std::find(out.begin(), out.end(), child) == out.end()) out.push_back(child);
  }
  return out;
}

/// Optimal string alignment distance (Levenshtein plus adjacent transpositions).
std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

std::string leaf_name(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? path : path.substr(dot + 1);
}

std::string parent_path(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? std::string() : path.substr(0, dot);
}

/// The closest known key or section, or "" when nothing is close.
std::string suggest_key(const std::string& path) {
  std::vector<std::string> known;
  for (const Key& k : key_table()) {
    known.push_back(k.path);
    for (std::string p = parent_path(k.path); !p.empty(); p = parent_path(p))
      if (std::find(known.begin(), known.end(), p) == known.end()) known.push_back(p);
  }
  const std::string leaf = leaf_name(path);
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const std::string& k : known) {
    const std::size_t d = edit_distance(path, k);
    if (d < best_d) best_d = d, best = k;
  }
  if (best_d <= std::max<std::size_t>(2, leaf.size() / 3)) return best;
  // The right name in the wrong section ("controller.kp" → "controller.wheel_pd.kp").
  best.clear();
  best_d = std::numeric_limits<std::size_t>::max();
  for (const std::string& k : known) {
    if (edit_distance(leaf, leaf_name(k)) > (leaf.size() > 4 ? 1u : 0u)) continue;
    const std::size_t d = edit_distance(path, k);
    if (d < best_d) best_d = d, best = k;
  }
  return best;
}

std::string unknown_key_message(const std::string& path) {
  const std::string s = suggest_key(path);
  if (!s.empty()) return path + ": unknown key; did you mean " + s + "?";
  const std::string section = parent_path(path);
  return path + ": unknown key; " + (section.empty() ? std::string("the top level") : section) +
         " takes: " + join(section_children(section), ", ");
}

// ---------------------------------------------------------------------------
// The load.

struct Loader {
  State s;
  Node root;
  Origin file;  ///< the scenario file (line 0)
  std::string overrides_name = kDefaultOverridesName;  ///< what errors in an override name as its file

  /// `robot: path` → the map inside that robot file, in place.
  void resolve_robot(Node& robot, const Origin& key_at) {
    if (robot.kind != Node::Kind::scalar) return;
    if (looks_like_number(robot) || robot.text.empty())
      fail_type(robot, "robot", "a path to a robot file or a map of robot keys");
    const std::string path = resolve_path(robot.at, robot.text);
    std::string error;
    const std::string text = read_text_file(path, &error);
    if (!error.empty())
      fail(robot.at.line ? robot.at : key_at, "robot", "robot = " + shown(robot) + ": cannot read robot file " +
                                                           path + ": " + error);
    Origin f{path, 0, fs::path(path).parent_path().string()};
    Node doc = parse_yaml(text, f, "");
    f.line = 1;
    if (doc.kind == Node::Kind::null) fail(f, "robot", "empty robot file: expected a top-level robot: map");
    if (doc.kind != Node::Kind::map)
      fail(doc.at, "robot", "expected a top-level robot: map of robot keys, got " + kind_name(doc));
    Node* inner = nullptr;
    for (Entry& e : doc.map) {
      if (e.key == "robot") {
        inner = &e.value;
        continue;
      }
      const std::string as_robot = "robot." + e.key;
      fail(e.at, e.key,
           e.key + ": unknown key; a robot file holds one top-level map, robot:" +
               (find_leaf(as_robot) ? " did you mean " + as_robot + "?" : std::string(" (robot.* keys)")));
    }
    if (!inner) fail(f, "robot", "expected a top-level robot: map of robot keys");
    if (inner->kind == Node::Kind::scalar)
      fail_type(*inner, "robot", "a map of robot keys (a robot file cannot point to another)");
    Node resolved = std::move(*inner);
    if (resolved.kind == Node::Kind::null) resolved.kind = Node::Kind::map;
    robot = std::move(resolved);
  }

  Entry* find_entry(Node& map, const std::string& key) {
    for (Entry& e : map.map)
      if (e.key == key) return &e;
    return nullptr;
  }

  void resolve_top_robot() {
    if (Entry* e = find_entry(root, "robot")) resolve_robot(e->value, e->at);
  }

  /// `KEY=VALUE`, the value parsed as YAML, set on the tree.
  void apply_override(const std::string& text) {
    const Origin o{overrides_name, 0, "", true};
    const auto eq = text.find('=');
    if (eq == std::string::npos) fail(o, "", "'" + text + "': expected KEY=VALUE, e.g. controller.gains.k_y=5");
    std::string key = text.substr(0, eq);
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    std::vector<std::string> parts;
    for (std::size_t start = 0;;) {
      const auto dot = key.find('.', start);
      parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    for (const std::string& p : parts)
      if (p.empty() || p.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") !=
                           std::string::npos)
        fail(o, key, "'" + text + "': '" + key + "' is not a key path (dotted names, e.g. controller.gains.k_y)");
    Node value = parse_yaml(text.substr(eq + 1), o, key);

    Node* cur = &root;
    std::string sofar;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (cur->kind == Node::Kind::null) cur->kind = Node::Kind::map;  // `plant:` left empty
      if (cur->kind != Node::Kind::map)
        fail(o, key, key + ": cannot set a key inside " + sofar + ", which is " + kind_name(*cur) + " (" +
                         located(cur->at.file, cur->at.line) + ")");
      Entry* e = find_entry(*cur, parts[i]);
      if (i + 1 == parts.size()) {
        if (e) {
          e->at = o;
          e->value = std::move(value);
        } else {
          cur->map.push_back({parts[i], o, std::move(value)});
        }
        return;
      }
      if (!e) {
        Node section;
        section.kind = Node::Kind::map;
        section.at = o;
        cur->map.push_back({parts[i], o, std::move(section)});
        e = &cur->map.back();
      }
      sofar = join_path(sofar, parts[i]);
      if (sofar == "robot") resolve_robot(e->value, e->at);
      cur = &e->value;
    }
  }

  void walk(const Node& map, const std::string& prefix) {
    for (const Entry& e : map.map) {
      const std::string path = join_path(prefix, e.key);
      s.seen[path] = from_override(e.value.at) ? e.value.at : e.at;
      if (const Key* k = find_leaf(path)) {
        k->set(s, e.value, path);
      } else if (is_section(path)) {
        if (e.value.kind == Node::Kind::null) continue;
        if (e.value.kind != Node::Kind::map)
          fail_type(e.value, path, "a map of " + join(section_children(path), ", "));
        walk(e.value, path);
      } else {
        fail(e.at, path, unknown_key_message(path));
      }
    }
  }

  /// Where a key (as the core's validators name it) was given; the nearest
  /// enclosing section's place when the key itself was not.
  Origin locate(std::string key) const {
    key = key.substr(0, key.find('['));
    key = key.substr(0, key.find(' '));
    if (key == "trajectory.waypoints") key = s.seen.count("trajectory.csv") ? "trajectory.csv" : "trajectory.points";
    for (std::string k = key; !k.empty(); k = parent_path(k)) {
      const auto it = s.seen.find(k);
      if (it != s.seen.end()) return it->second;
    }
    Origin top = file;
    top.line = root.at.line;
    return top;
  }

  [[noreturn]] void fail_param(const ParamError& e, const std::string& prefix_from = "",
                               const std::string& prefix_to = "", const std::string& note = "") {
    std::string key = e.key;
    if (!prefix_from.empty() && key.compare(0, prefix_from.size(), prefix_from) == 0)
      key = prefix_to + key.substr(prefix_from.size());
    ParamError renamed = e;
    renamed.key = key.c_str();
    fail(locate(key), key.substr(0, key.find('[')), renamed.message() + note);
  }

  void check_required() {
    for (const Key& k : key_table()) {
      if (!k.required || s.seen.count(k.path)) continue;
      Origin at = locate(k.path);
      fail(at, k.path, k.path + ": required key missing (" + k.description + unit_suffix(k.unit) +
                           (k.type.find('|') != std::string::npos ? ": one of " + k.type : std::string()) + ")");
    }
  }

  /// Keys a choice makes irrelevant (trajectory.radius for a line) are
  /// errors, except file keys when --set switched the choice.
  void check_applicability() {
    for (const auto& [path, at] : s.seen) {
      const Key* k = find_leaf(path);
      if (!k || k->when_key.empty()) continue;
      const auto c = s.choices.find(k->when_key);
      const Key* selector = find_leaf(k->when_key);
      const std::string value = c != s.choices.end() ? c->second : selector ? selector->default_text : "";
      if (std::find(k->when_values.begin(), k->when_values.end(), value) != k->when_values.end()) continue;
      const auto sel = s.seen.find(k->when_key);
      if (sel != s.seen.end() && from_override(sel->second) && !from_override(at)) continue;
      fail(at, path, path + ": not used when " + k->when_key + " is " + value + " (only for " +
                         join(k->when_values, ", ") + ")");
    }
  }

  void load_weights() {
    const Origin at = s.seen.at("controller.direct_model.weights");
    const std::string key = "controller.direct_model.weights";
    if (s.weights.empty()) fail(at, key, key + ": expected a path to a weights file, got an empty string");
    const std::string path = resolve_path(at, s.weights);
    std::string error;
    s.cfg.controller.direct_model_weights_text = read_text_file(path, &error);
    if (!error.empty()) fail(at, key, key + " = " + s.weights + ": cannot read " + path + ": " + error);
    DirectModel<double>::Net net;
    if (!from_text(net, s.cfg.controller.direct_model_weights_text, &error))
      fail(at, key, key + " = " + s.weights + ": " + error);
  }

  void load_waypoints_csv() {
    const Origin at = s.seen.at("trajectory.csv");
    const std::string key = "trajectory.csv";
    if (s.csv.empty()) fail(at, key, key + ": expected a path to a CSV file, got an empty string");
    const std::string path = resolve_path(at, s.csv);
    std::string error;
    const std::string text = read_text_file(path, &error);
    if (!error.empty()) fail(at, key, key + " = " + s.csv + ": cannot read " + path + ": " + error);
    std::vector<Waypoint<double>> w;
    std::vector<int> lines;
    bool header = false;
    int line_no = 0;
    for (std::size_t pos = 0; pos < text.size();) {
      std::size_t end = text.find('\n', pos);
      if (end == std::string::npos) end = text.size();
      std::string line = text.substr(pos, end - pos);
      pos = end + 1;
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const Origin here{path, line_no, ""};
      const auto first = line.find_first_not_of(" \t");
      if (first == std::string::npos || line[first] == '#') continue;
      std::vector<std::string> fields;
      for (std::size_t a = 0;;) {
        const auto comma = line.find(',', a);
        std::string f = line.substr(a, comma == std::string::npos ? std::string::npos : comma - a);
        f.erase(0, f.find_first_not_of(" \t"));
        f.erase(f.find_last_not_of(" \t") + 1);
        fields.push_back(f);
        if (comma == std::string::npos) break;
        a = comma + 1;
      }
      if (!header) {
        if (fields != std::vector<std::string>{"t", "x", "y"})
          fail(here, key, key + ": expected the header line t,x,y, got '" + line.substr(0, 40) + "'");
        header = true;
        continue;
      }
      if (fields.size() != 3)
        fail(here, key, key + ": expected 3 comma-separated numbers t,x,y [s, m, m], got " +
                            std::to_string(fields.size()) + " field" + (fields.size() == 1 ? "" : "s"));
      double v[3];
      for (int i = 0; i < 3; ++i)
        if (!parse_double(fields[std::size_t(i)], &v[i]) || !std::isfinite(v[i]))
          fail(here, key, key + ": column " + "txy"[i] + " = '" + fields[std::size_t(i)].substr(0, 40) +
                              "': expected a finite number");
      w.push_back({v[0], v[1], v[2]});
      lines.push_back(line_no);
    }
    if (!header) fail(Origin{path, 1, ""}, key, key + ": empty CSV file: expected a header line t,x,y and rows");
    if (w.size() < 2)
      fail(Origin{path, line_no, ""}, key, key + ": expected at least 2 waypoint rows, got " + std::to_string(w.size()));
    check_increasing_times(
        w, [&](std::size_t i) { return Origin{path, lines[i], ""}; },
        [&](std::size_t i) { return key + " (waypoint row " + std::to_string(i + 1) + ")"; }, key);
    s.cfg.trajectory.waypoints = std::move(w);
  }

  void finish(const std::string& default_name) {
    check_required();
    check_applicability();
    ScenarioConfig& c = s.cfg;
    if (!s.seen.count("name")) c.name = default_name;
    if (c.trajectory.type == TrajectoryConfig::Type::waypoints) {
      const bool points = s.seen.count("trajectory.points") > 0, csv = s.seen.count("trajectory.csv") > 0;
      if (points && csv)
        fail(s.seen.at("trajectory.csv"), "trajectory.csv", "trajectory.csv: give trajectory.points or trajectory.csv, not both");
      if (!points && !csv)
        fail(locate("trajectory.points"), "trajectory.points",
             "trajectory.points: required when trajectory.type is waypoints (or trajectory.csv)");
      if (csv) load_waypoints_csv();
    }

    // The nominal robot and the controller first, then the plant built from them.
    ParamError e;
    if (!(e = c.robot.validate()).ok()) fail_param(e);
    c.plant.robot = c.robot;
    std::string scaled;
    for (const RobotKey& rk : robot_keys()) {
      if (s.seen.count(std::string("plant.robot.") + rk.name)) c.plant.robot.*rk.member = s.plant_robot.*rk.member;
      if (rk.scale == RobotKey::mass) c.plant.robot.*rk.member *= s.mass_scale;
      if (rk.scale == RobotKey::inertia) c.plant.robot.*rk.member *= s.inertia_scale;
    }
    if (!(e = c.plant.validate()).ok()) {
      // A plant robot key that was not overridden got its value from the
      // nominal robot and the scales: point at the scale.
      std::string key = e.key;
      std::string note;
      if (key.compare(0, 6, "robot.") == 0) {
        key = "plant." + key;
        const std::string name = key.substr(12);
        if (!s.seen.count(key)) {
          for (const RobotKey& rk : robot_keys())
            if (name == rk.name && rk.scale != RobotKey::none) {
              const std::string scale = rk.scale == RobotKey::mass ? "plant.mass_scale" : "plant.inertia_scale";
              if (s.seen.count(scale)) s.seen[key] = s.seen.at(scale);
            }
          note = " (the plant robot: robot.* with plant.robot.* overrides, masses x" + format_number(s.mass_scale) +
                 ", inertias x" + format_number(s.inertia_scale) + ")";
        }
      }
      fail_param(e, "robot.", "plant.robot.", note);
    }
    if (!(e = c.simulation_params<double>().validate()).ok()) fail_param(e);
    if (!(e = c.mujoco.validate(c.control_period)).ok()) fail_param(e);
    if (!(e = backstepping_params<double>(c).validate()).ok()) fail_param(e);
    if (!(e = c.controller.pure_pursuit.validate()).ok()) fail_param(e);
    if (!(e = c.controller.nmpc.validate()).ok()) fail_param(e);
    if (s.seen.count("controller.direct_model.weights")) load_weights();
    try {
      (void)make_trajectory<double>(c.trajectory);
      ScenarioConfig probe = c;  // validate the controller without pre-training it
      probe.controller.pretrain = false;
      (void)make_controller<double>(probe);
    } catch (const InvalidParameter& ip) {
      const std::string& key = ip.key();
      std::string msg = ip.what();
      if (key == "trajectory.waypoints[].t" || key == "trajectory.waypoints[].x" || key == "trajectory.waypoints[].y" ||
          key == "trajectory.waypoints")
        msg = (s.seen.count("trajectory.csv") ? "trajectory.csv" : "trajectory.points") + msg.substr(msg.find(' '));
      fail(locate(key), key.substr(0, key.find('[')), msg);
    } catch (const std::invalid_argument& ia) {
      fail(locate("controller.type"), "controller.type", ia.what());
    }
  }

  ScenarioConfig load(const std::string& text, const std::string& display, const std::vector<std::string>& overrides,
                      const std::string& base_dir, const std::string& default_name, const std::string& overrides_as) {
    file = Origin{display, 0, base_dir};
    overrides_name = overrides_as;
    root = parse_yaml(text, file, "");
    if (root.kind == Node::Kind::null)
      fail(Origin{display, 1, base_dir}, "", "empty file: expected a map of scenario keys (see config/README.md)");
    if (root.kind != Node::Kind::map)
      fail(root.at, "", "expected a map of scenario keys at the top level, got " + kind_name(root));
    resolve_top_robot();
    for (const std::string& o : overrides) apply_override(o);
    resolve_top_robot();  // an override may have set `robot` to a path
    walk(root, "");
    finish(default_name);
    return s.cfg;
  }
};

std::string file_stem(const std::string& path) { return fs::path(path).stem().string(); }

}  // namespace

ScenarioConfig load_scenario(const std::string& path, const std::vector<std::string>& overrides,
                             const std::string& overrides_name) {
  std::string error;
  const std::string text = read_text_file(path, &error);
  if (!error.empty()) throw ConfigError(path, 0, "", "cannot read scenario file: " + error);
  return Loader().load(text, path, overrides, fs::path(path).parent_path().string(), file_stem(path),
                       overrides_name);
}

ScenarioConfig load_scenario_string(const std::string& yaml, const std::string& name_for_errors,
                                    const std::vector<std::string>& overrides, const std::string& base_dir,
                                    const std::string& overrides_name) {
  return Loader().load(yaml, name_for_errors, overrides, base_dir, file_stem(name_for_errors), overrides_name);
}

RobotParams<double> load_robot(const std::string& path) {
  // A scenario that holds only `robot: <path>` and what the load needs.
  Loader l;
  l.file = Origin{path, 0, ""};
  Node robot;
  robot.kind = Node::Kind::scalar;
  robot.text = path;
  robot.at = Origin{path, 0, ""};
  l.resolve_robot(robot, robot.at);
  l.walk(robot, "robot");
  ParamError e = l.s.cfg.robot.validate();
  if (!e.ok()) l.fail_param(e);
  return l.s.cfg.robot;
}

const std::vector<KeyInfo>& scenario_keys() {
  static const std::vector<KeyInfo> info = [] {
    std::vector<KeyInfo> v;
    State defaults;
    for (const Key& k : key_table()) {
      KeyInfo i;
      i.path = k.path;
      i.type = k.type;
      i.unit = k.unit;
      i.default_value = k.required ? "(required)" : k.show_default ? k.show_default(defaults) : k.default_text;
      if (!k.required && !k.default_text.empty()) i.default_value = k.default_text;
      i.range = k.range;
      if (!k.when_key.empty()) i.applies_to = k.when_key + ": " + join(k.when_values, ", ");
      i.description = k.description;
      i.required = k.required;
      v.push_back(i);
    }
    return v;
  }();
  return info;
}

std::string format_key_table(bool markdown) {
  const auto& keys = scenario_keys();
  std::string out;
  if (markdown) {
    out += "| key | type | unit | default | range | only for | meaning |\n";
    out += "|---|---|---|---|---|---|---|\n";
    const auto cell = [](std::string s) {
      std::string r;
      for (char c : s) r += c == '|' ? std::string("\\|") : std::string(1, c);
      return r;
    };
    for (const KeyInfo& k : keys)
      out += "| `" + k.path + "` | " + cell(k.type) + " | " + cell(k.unit) + " | " + cell(k.default_value) + " | " +
             cell(k.range) + " | " + cell(k.applies_to) + " | " + cell(k.description) + " |\n";
    return out;
  }
  std::size_t w_key = 3, w_type = 4, w_unit = 4, w_def = 7;
  for (const KeyInfo& k : keys) {
    w_key = std::max(w_key, k.path.size());
    w_type = std::max(w_type, k.type.size());
    w_unit = std::max(w_unit, k.unit.size());
    w_def = std::max(w_def, k.default_value.size());
  }
  const auto pad = [](const std::string& s, std::size_t w) { return s + std::string(w > s.size() ? w - s.size() : 0, ' '); };
  out += pad("KEY", w_key) + "  " + pad("TYPE", w_type) + "  " + pad("UNIT", w_unit) + "  " + pad("DEFAULT", w_def) +
         "  RANGE / MEANING\n";
  for (const KeyInfo& k : keys) {
    std::string tail = k.range.empty() ? "" : k.range + "; ";
    tail += k.description;
    if (!k.applies_to.empty()) tail += " (only for " + k.applies_to + ")";
    out += pad(k.path, w_key) + "  " + pad(k.type, w_type) + "  " + pad(k.unit.empty() ? "-" : k.unit, w_unit) + "  " +
           pad(k.default_value, w_def) + "  " + tail + "\n";
  }
  return out;
}

}  // namespace backstep::io
