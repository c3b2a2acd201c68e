// The result tables of docs/results/comparison.md (the paper's results,
// moved there from the README by issue 32), recomputed and held to the
// digits printed there. Each number in a table is read from that file itself
// and must equal the measurement to half a unit in its last printed digit
// (0.873 means [0.8725, 0.8735]; 2.4e-9 means [2.35e-9, 2.45e-9]); a
// percentage in brackets likewise. A change that moves a figure fails here
// until the file says the new figure; nothing is printed that is not
// checked. The README's headline table is rows of the adaptive-tuning table,
// held equal to them cell by cell.
// Double precision, the default scenario definitions (paper_scenario, which
// a test holds equal to config/scenarios/).
#include "test_support.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "backstep/scenario.hpp"
#include "support/test_paths.hpp"

namespace backstep {
namespace readme_figures_test {
namespace {

using Row = std::vector<std::string>;

// The file the result tables live in, and the README that quotes one of them.
const char* const kResults = "docs/results/comparison.md";
const char* const kReadme = "README.md";

std::string document_text(const std::string& file) {
  std::ifstream in(test::source_dir() + "/" + file);
  EXPECT_TRUE(in) << file << " not found";
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  // U+2212 MINUS SIGN as ASCII, so the numbers parse.
  for (std::size_t p; (p = s.find("\xe2\x88\x92")) != std::string::npos;) s.replace(p, 3, "-");
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(' '), e = s.find_last_not_of(' ');
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

/// The first Markdown table of `file` after the line that contains
/// `caption`: rows by their first cell (header and separator skipped).
std::map<std::string, Row> document_table(const std::string& file, const std::string& caption) {
  const std::string text = document_text(file);
  std::map<std::string, Row> rows;
  std::size_t at = text.find(caption);
  if (at == std::string::npos) {
    ADD_FAILURE() << file << " has no line with \"" << caption << "\"";
    return rows;
  }
  std::istringstream lines(text.substr(at));
  std::string line;
  std::getline(lines, line);  // the caption
  bool in_table = false, header = true;
  while (std::getline(lines, line)) {
    if (line.rfind("|", 0) != 0) {
      if (in_table) break;
      continue;
    }
    in_table = true;
    if (header || line.rfind("|---", 0) == 0) {
      header = false;
      continue;
    }
    Row cells;
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '|' && line[i - 1] != '\\') {
        cells.push_back(trim(cell));
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    rows[cells.at(0)] = cells;
  }
  return rows;
}

/// A table of the results file (docs/results/comparison.md).
std::map<std::string, Row> readme_table(const std::string& caption) { return document_table(kResults, caption); }

struct Printed {
  double value = 0, half_unit = 0;
  bool found = false;
};

/// The number a cell starts with (after `from`), and half a unit of its last digit.
Printed printed_number(const std::string& cell, std::size_t from = 0) {
  Printed p;
  std::size_t i = from;
  while (i < cell.size() && !(std::isdigit(static_cast<unsigned char>(cell[i])) || cell[i] == '-' || cell[i] == '+'))
    ++i;
  std::size_t j = i;
  if (j < cell.size() && (cell[j] == '-' || cell[j] == '+')) ++j;
  int decimals = 0;
  bool point = false;
  while (j < cell.size() && (std::isdigit(static_cast<unsigned char>(cell[j])) || cell[j] == '.')) {
    if (cell[j] == '.') point = true;
    else if (point) ++decimals;
    ++j;
  }
  int exponent = 0;
  std::size_t end = j;
  if (j < cell.size() && (cell[j] == 'e' || cell[j] == 'E')) {
    exponent = std::stoi(cell.substr(j + 1));
    end = cell.find_first_not_of("-+0123456789", j + 1);
    if (end == std::string::npos) end = cell.size();
  }
  if (j == i || (j == i + 1 && !std::isdigit(static_cast<unsigned char>(cell[i])))) return p;
  p.value = std::stod(cell.substr(i, end - i));
  p.half_unit = 0.5 * std::pow(10.0, exponent - decimals);
  p.found = true;
  return p;
}

/// The percentage in brackets, "(+1.1 %)", if any.
Printed printed_percent(const std::string& cell) {
  const std::size_t open = cell.find('(');
  if (open == std::string::npos || cell.find('%', open) == std::string::npos) return {};
  return printed_number(cell, open + 1);
}

void expect_printed(const std::string& what, const std::string& cell, double measured) {
  const Printed p = printed_number(cell);
  ASSERT_TRUE(p.found) << what << ": no number in the table's cell \"" << cell << "\"";
  // 1e-9 relative: a value exactly on a rounding boundary may print either way.
  EXPECT_LE(std::abs(measured - p.value), p.half_unit * (1 + 1e-9))
      << what << ": the table says " << cell << ", measured " << measured;
}

void expect_printed_percent(const std::string& what, const std::string& cell, double measured_percent) {
  const Printed p = printed_percent(cell);
  ASSERT_TRUE(p.found) << what << ": no (… %) in the table's cell \"" << cell << "\"";
  EXPECT_LE(std::abs(measured_percent - p.value), p.half_unit * (1 + 1e-9))
      << what << ": the table says " << cell << ", measured " << measured_percent << " %";
}

const Row& row(const std::map<std::string, Row>& t, const std::string& name, std::size_t cells) {
  static const Row empty(16);
  const auto it = t.find(name);
  if (it == t.end() || it->second.size() < cells) {
    ADD_FAILURE() << "The table has no row \"" << name << "\" with " << cells << " cells";
    return empty;
  }
  return it->second;
}

Metrics metrics_of(const ScenarioConfig& s, const std::string& controller) {
  ScenarioRun<double> r(s, controller);
  EXPECT_EQ(r.simulation().run(), 0) << s.name << " " << controller;
  return r.simulation().metrics();
}

ScenarioConfig detuned(ScenarioConfig s) {
  s.controller.backstepping.gains = {1, 5, 2};
  return s;
}

TEST(ReadmeFigures, FixedGainTable) {
  const auto t = readme_table("Fixed-gain back-stepping on the paper's scenarios");
  for (const std::string& name : paper_scenario_names()) {
    const Metrics m = metrics_of(paper_scenario(name), "fixed");
    const Row& r = row(t, name, 5);
    expect_printed(name + " IAE", r[1], m.position_iae);
    expect_printed(name + " steady-state RMS", r[2], m.position_steady_rms);
    expect_printed(name + " reach time", r[3], m.reach_time);
    expect_printed(name + " max |tau|", r[4], m.torque_max);
  }
}

TEST(ReadmeFigures, AdaptiveTuningTable) {
  const auto t = readme_table("Adaptive gain tuning, position IAE [m s]");
  const char* controllers[] = {"fixed", "adaptive-exact", "adaptive-nn"};
  double mean_cut[3] = {0, 0, 0};
  for (bool det : {false, true}) {
    for (const std::string& name : paper_scenario_names()) {
      const ScenarioConfig s = det ? detuned(paper_scenario(name)) : paper_scenario(name);
      const std::string label = det ? (name == "linear" ? "detuned (K_y 5, K_θ 2): linear" : "detuned: " + name)
                                    : "paper gains: " + name;
      const Row& r = row(t, label, 4);
      const double fixed = metrics_of(s, "fixed").position_iae;
      expect_printed(label + " fixed", r[1], fixed);
      for (int c = 1; c < 3; ++c) {
        const double iae = metrics_of(s, controllers[c]).position_iae;
        expect_printed(label + " " + controllers[c], r[1 + c], iae);
        expect_printed_percent(label + " " + controllers[c], r[1 + c], 100 * (iae / fixed - 1));
        if (det) mean_cut[c] += (1 - iae / fixed) / 4;
      }
    }
  }
  const Row& cut = row(t, "detuned: mean cut", 4);
  for (int c = 1; c < 3; ++c) expect_printed(std::string("mean cut ") + controllers[c], cut[1 + c], 100 * mean_cut[c]);
  for (bool det : {false, true}) {
    const ScenarioConfig s = det ? detuned(paper_scenario("circular_mismatch")) : paper_scenario("circular_mismatch");
    const std::string label = det ? "circular_mismatch, detuned" : "circular_mismatch, paper gains";
    const Row& r = row(t, label, 4);
    for (int c = 0; c < 3; ++c) expect_printed(label + " " + controllers[c], r[1 + c], metrics_of(s, controllers[c]).position_iae);
  }
}

TEST(ReadmeFigures, ComputedTorqueTable) {
  const auto t = readme_table("Computed torque, position IAE [m s]");
  std::vector<std::pair<std::string, ScenarioConfig>> cases;
  for (const std::string& name : paper_scenario_names()) cases.emplace_back(name, paper_scenario(name));
  cases.emplace_back("circular_mismatch", paper_scenario("circular_mismatch"));
  cases.emplace_back("circular_mismatch, detuned", detuned(paper_scenario("circular_mismatch")));
  for (const auto& [label, s] : cases) {
    const Row& r = row(t, label, 4);
    int i = 1;
    for (const char* c : {"fixed", "computed-torque", "nn-computed-torque"})
      expect_printed(label + " " + c, r[i++], metrics_of(s, c).position_iae);
  }
}

// The README's one table: rows of the adaptive-tuning table above, quoted
// cell for cell, so the README prints no figure that is not checked.
TEST(ReadmeFigures, HeadlineTableQuotesTheResults) {
  const auto headline = document_table(kReadme, "## The result in one table");
  const auto results = readme_table("Adaptive gain tuning, position IAE [m s]");
  ASSERT_GE(headline.size(), 4u) << "README.md: the headline table has too few rows";
  for (const auto& [name, cells] : headline) {
    const Row& r = row(results, name, cells.size());
    EXPECT_EQ(cells, r) << "README.md's headline row \"" << name << "\" differs from " << kResults;
  }
}

// The reader of the tables above: what it takes from a cell.
TEST(ReadmeFigures, CellsParseAsPrinted) {
  Printed p = printed_number("0.873");
  EXPECT_EQ(p.value, 0.873);
  EXPECT_DOUBLE_EQ(p.half_unit, 0.0005);
  p = printed_number("2.4e-9");
  EXPECT_EQ(p.value, 2.4e-9);
  EXPECT_DOUBLE_EQ(p.half_unit, 0.5e-10);
  p = printed_number("23.42 (after the last corner)");
  EXPECT_EQ(p.value, 23.42);
  EXPECT_DOUBLE_EQ(p.half_unit, 0.005);
  p = printed_percent("0.884 (-40.7 %)");
  EXPECT_EQ(p.value, -40.7);
  EXPECT_DOUBLE_EQ(p.half_unit, 0.05);
  EXPECT_EQ(printed_number("43.5 %").value, 43.5);
  EXPECT_FALSE(printed_number("").found);
  EXPECT_FALSE(printed_percent("1.761").found);
}

}  // namespace
}  // namespace readme_figures_test
}  // namespace backstep
