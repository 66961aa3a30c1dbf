// A strict reader over toml++ tables for the case loader: typed getters that fail with
// FILE:LINE, and a check that a table holds only keys the schema knows ("did you mean ...?").
#pragma once

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <toml++/toml.h>

#include "case/case_config.hpp"

namespace greenmps::toml_reader {

/// Where each node of a document came from: the case file (its source line), or a --set
/// override, reported as FILE "--set KEY=VALUE" and line 0.
class Origins {
 public:
  explicit Origins(std::string file) : file_(std::move(file)) {}
  /// A document made from the case rather than read from it (the elements [green_water]
  /// generates): every node an override did not write is reported at `line` of `file`.
  Origins(std::string file, int line) : file_(std::move(file)), fixed_line_(line) {}
  const std::string& file() const { return file_; }

  /// Registers the override `text`; its index marks the nodes it writes (markOverride).
  std::size_t addOverride(const std::string& text);
  /// Marks `node` and every node below it as written by the override of index `text`.
  void markOverride(const toml::node& node, std::size_t text);

  /// FILE and LINE for a message about `node`. A null node means "the document" (line 1).
  std::string fileOf(const toml::node* node) const;
  int lineOf(const toml::node* node) const;

  /// Throws CaseError at `node`.
  [[noreturn]] void fail(const toml::node* node, const std::string& message) const;

 private:
  std::string file_;
  int fixed_line_ = 0;                                            // 0: each node's own source line
  std::vector<std::string> texts_;                                // the overrides' texts
  std::unordered_map<const toml::node*, std::size_t> overrides_;  // node: index in texts_
};

/// An allowed interval for a number; a bound may be named after another key ("time.step").
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  std::string lo_name;
  std::string hi_name;

  bool contains(double v) const;
  /// The bound that `v` breaks: "> 0", ">= time.step (0.001)", "<= 1".
  std::string violated(double v) const;
};
Range greaterThan(double lo);
Range atLeast(double lo);
/// `brackets` is two characters among "[(" and "])", e.g. in(0, 1, "(]") for 0 < v <= 1.
Range in(double lo, double hi, std::string_view brackets);

/// Where a position may lie [m]: within 10 km of the origin (a green-water flume is metres; a
/// coordinate past this is a slip of units or exponent, and would overflow the lattice's
/// node indices at a fine spacing).
inline constexpr double kMaxCoordinate = 1.0e4;
Range coordinateRange();

/// The shortest text that reads back as exactly `v` (std::to_chars).
std::string formatNumber(double v);
std::string formatPoint(const Point2& p);  // "[x, y]"
/// "string", "integer", "float", "boolean", "table", "array", "date", "time", "date-time".
std::string typeName(const toml::node& node);
/// `s` between double quotes, for messages.
std::string inQuotes(std::string_view s);
/// `s` without its leading and trailing spaces and tabs.
std::string trim(std::string_view s);
/// Optimal-string-alignment edit distance (insertions, deletions, substitutions, swaps).
int editDistance(std::string_view a, std::string_view b);

/// Parses a TOML document; a syntax error throws CaseError at its line.
toml::table parseDocument(std::string_view text, const std::string& source_name);

/// Conversions of single nodes; `path` names the node in messages ("physics.gravity").
double toNumber(const toml::node& node, const std::string& path, const Origins& origins);
/// A point [x, y]; each coordinate must lie in `range` (default: kCoordinateRange).
Point2 toPoint(const toml::node& node, const std::string& path, const Origins& origins,
               const Range& range);
Point2 toPoint(const toml::node& node, const std::string& path, const Origins& origins);

/// Reads one table of the schema. The table may be absent (null): optional keys then give
/// their defaults and required keys fail at line 1 of the document.
class TableReader {
 public:
  /// `path` prefixes key names in messages ("time" gives "time.step"; "" at the top level);
  /// `title` names the table in unknown-key messages ("[time]", "[[fluid]]", "fluid.0.box").
  TableReader(const toml::table* table, std::string path, std::string title,
              const Origins& origins);

  /// Fails at the first key (in document order) not in `known`, suggesting a known key
  /// within edit distance 2. `hint`, when given, may explain a key that is known elsewhere.
  void expectKeys(const std::vector<std::string_view>& known,
                  const std::function<std::string(std::string_view)>& hint = {}) const;

  const toml::table* table() const { return table_; }
  const Origins& origins() const { return *origins_; }
  int line() const { return origins_->lineOf(table_); }
  const std::string& tablePath() const { return path_; }
  std::string path(std::string_view key) const;  // tablePath() + "." + key
  bool has(std::string_view key) const { return get(key) != nullptr; }
  const toml::node* get(std::string_view key) const;
  /// The node at `key`; fails with "missing required key PATH" at the table when absent.
  const toml::node& required(std::string_view key) const;

  double number(std::string_view key, double fallback, const Range& range = {}) const;
  double requiredNumber(std::string_view key, const Range& range = {}) const;
  int integer(std::string_view key, int fallback, int lo, int hi) const;
  bool boolean(std::string_view key, bool fallback) const;
  std::string string(std::string_view key, const std::string& fallback) const;
  std::string requiredString(std::string_view key) const;
  /// A string that must be one of `allowed`; the error lists them.
  std::string choice(std::string_view key, const std::string& fallback,
                     const std::vector<std::string_view>& allowed) const;
  /// A method option (mps/method.hpp): one of ChoiceNames<E>'s names, as choice().
  template <class E>
  E choiceOf(std::string_view key, E fallback) const {
    const auto& names = ChoiceNames<E>::list;
    const std::string name = choice(key, std::string(nameOf(fallback)),
                                    std::vector<std::string_view>(names.begin(), names.end()));
    return *valueNamed<E>(name);
  }
  /// A point whose coordinates lie in `range` (positions: kCoordinateRange, the default).
  Point2 point(std::string_view key, const Point2& fallback, const Range& range) const;
  Point2 point(std::string_view key, const Point2& fallback) const;
  Point2 requiredPoint(std::string_view key) const;

  /// A sub-table (a reader over null when absent); fails when the key holds something else.
  TableReader subTable(std::string_view key) const;
  /// The elements of an array of tables ([[key]]); empty when absent.
  std::vector<TableReader> tableArray(std::string_view key) const;

  /// Throws CaseError at the node of `key`, or at this table when the key is absent.
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;
  [[noreturn]] void failHere(const std::string& message) const;

 private:
  const toml::table* table_;
  std::string path_;
  std::string title_;
  const Origins* origins_;
};

}  // namespace greenmps::toml_reader
