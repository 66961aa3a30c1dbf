// The strict toml++ table reader behind case_loader: every message is "FILE:LINE: what".
// Numbers accept TOML integers and floats; integers accept only integers; NaN/inf are refused.
#include "case/toml_reader.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>
#include <tuple>

#include "case/case_error.hpp"

namespace greenmps::toml_reader {

namespace {

std::string quotedList(const std::vector<std::string_view>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) out += (i ? ", " : "") + inQuotes(names[i]);
  return out;
}

void checkFinite(double v, const toml::node& node, const std::string& path,
                 const Origins& origins) {
  if (!std::isfinite(v)) origins.fail(&node, path + " = " + formatNumber(v) + " must be finite");
}

void checkRange(double v, const Range& range, const toml::node& node, const std::string& path,
                const Origins& origins) {
  if (!range.contains(v)) {
    origins.fail(&node, path + " = " + formatNumber(v) + " must be " + range.violated(v));
  }
}

}  // namespace

std::string inQuotes(std::string_view s) {
  return "\"" + std::string(s) + "\"";
}

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  return std::string(s.substr(b, s.find_last_not_of(" \t") - b + 1));
}

// ---- Origins ------------------------------------------------------------------------------

std::size_t Origins::addOverride(const std::string& text) {
  // Each text is kept once, the nodes hold its index: an override marks every table on its
  // path and every element of its value, and a copy each made a 60 kB key of 5 000 parts take
  // 300 MB (found by fuzzing).
  texts_.push_back(text);
  return texts_.size() - 1;
}

void Origins::markOverride(const toml::node& node, std::size_t text) {
  overrides_[&node] = text;
  if (const auto* t = node.as_table()) {
    for (auto&& [key, child] : *t) markOverride(child, text);
  } else if (const auto* a = node.as_array()) {
    for (const auto& child : *a) markOverride(child, text);
  }
}

std::string Origins::fileOf(const toml::node* node) const {
  if (node) {
    if (auto it = overrides_.find(node); it != overrides_.end())
      return "--set " + texts_[it->second];
  }
  return file_;
}

int Origins::lineOf(const toml::node* node) const {
  if (node && overrides_.count(node)) return 0;
  if (fixed_line_ > 0) return fixed_line_;
  if (!node) return 1;
  // Tables made implicitly (by a dotted header or an override path) may have no position.
  return std::max(1, static_cast<int>(node->source().begin.line));
}

void Origins::fail(const toml::node* node, const std::string& message) const {
  throw CaseError(fileOf(node), lineOf(node), message);
}

// ---- Range and formatting -----------------------------------------------------------------

bool Range::contains(double v) const {
  const bool lo_ok = lo_open ? v > lo : v >= lo;
  const bool hi_ok = hi_open ? v < hi : v <= hi;
  return lo_ok && hi_ok;
}

std::string Range::violated(double v) const {
  auto bound = [](double b, const std::string& name) {
    return name.empty() ? formatNumber(b) : name + " (" + formatNumber(b) + ")";
  };
  const bool lo_ok = lo_open ? v > lo : v >= lo;
  if (!lo_ok) return (lo_open ? "> " : ">= ") + bound(lo, lo_name);
  return (hi_open ? "< " : "<= ") + bound(hi, hi_name);
}

Range greaterThan(double lo) {
  return Range{lo, Range{}.hi, true, false, {}, {}};
}
Range atLeast(double lo) {
  return Range{lo, Range{}.hi, false, false, {}, {}};
}
Range in(double lo, double hi, std::string_view brackets) {
  return Range{lo, hi, brackets.at(0) == '(', brackets.at(1) == ')', {}, {}};
}

namespace {

/// The length of the well-formed UTF-8 sequence of a non-ASCII character at text[k], 0 when
/// it is malformed (overlong, surrogate, past U+10FFFF, truncated).
std::size_t utf8Length(std::string_view text, std::size_t k) {
  const auto b = [&](std::size_t j) {
    return j < text.size() ? static_cast<unsigned char>(text[j]) : 0u;
  };
  const unsigned lead = b(k);
  std::size_t len = 0;
  unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (lead >= 0xC2 && lead <= 0xDF) {
    len = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    len = 3;
    if (lead == 0xE0) lo = 0xA0;
    if (lead == 0xED) hi = 0x9F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    len = 4;
    if (lead == 0xF0) lo = 0x90;
    if (lead == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (b(k + 1) < lo || b(k + 1) > hi) return 0;
  for (std::size_t j = 2; j < len; ++j) {
    if (b(k + j) < 0x80 || b(k + j) > 0xBF) return 0;
  }
  return len;
}

bool bareKeyCharacter(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
}

/// toml++ 3.3.0 assumes (TOML_ASSERT_ASSUME, undefined behaviour in a release build) that a
/// table header's key starts with a bare-key character or a quote (marzer/tomlplusplus#301:
/// "[[=", "[[[1]]]"). This scan finds such headers first and reports them the way toml++
/// would, so the parser never sees them. It tracks strings, comments and brackets so that
/// arrays of arrays and inline tables in values are not mistaken for headers. It also refuses
/// non-ASCII bytes outside strings and comments (invalid TOML 1.0, and toml++ reaches
/// TOML_UNREACHABLE on U+FC6E..U+FEFE there).
void refuseWhatTomlppAssumesAway(std::string_view text, const std::string& source_name) {
  int line = 1, depth = 0;
  bool line_start = true;
  const std::size_t n = text.size();
  auto at = [&](std::size_t k) { return k < n ? text[k] : '\0'; };
  for (std::size_t k = 0; k < n; ++k) {
    const char c = text[k];
    if (c == '\n') {
      ++line;
      line_start = true;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r') continue;
    if (c == '#') {
      while (k + 1 < n && text[k + 1] != '\n') ++k;
      continue;
    }
    if (c == '"' || c == '\'') {
      const bool multi = at(k + 1) == c && at(k + 2) == c;
      k += multi ? 3 : 1;
      for (; k < n; ++k) {
        if (c == '"' && text[k] == '\\') {
          if (at(k + 1) == '\n') ++line;
          ++k;
          continue;
        }
        if (text[k] == '\n') {
          ++line;
          if (!multi) break;  // an unterminated string: toml++ reports it
        }
        if (text[k] == c && (!multi || (at(k + 1) == c && at(k + 2) == c))) {
          if (multi) k += 2;
          break;
        }
      }
      line_start = false;
      continue;
    }
    if (c == '[' && depth == 0 && line_start) {
      std::size_t j = k + 1;
      if (at(j) == '[') ++j;
      while (at(j) == ' ' || at(j) == '\t') ++j;
      const char first = at(j);
      if (!bareKeyCharacter(first) && first != '"' && first != '\'') {
        throw CaseError(source_name, line,
                        std::string("TOML syntax error: Error while parsing key: expected bare "
                                    "key starting character or string delimiter, saw '") +
                            (first == '\n' || first == '\0' ? std::string("end of line")
                                                            : std::string(1, first)) +
                            "'");
      }
      while (k + 1 < n && text[k + 1] != '\n') ++k;  // the header's rest: no values in it
      continue;
    }
    if (static_cast<unsigned char>(c) >= 0x80) {
      // TOML 1.0 allows non-ASCII text only in strings and comments; toml++ 3.3.0 reaches
      // TOML_UNREACHABLE on some code points where it expects whitespace (U+FC6E..U+FEFE).
      // A leading byte-order mark is allowed; at malformed UTF-8 the scan ends and toml++
      // reports it ("invalid utf-8 sequence").
      const std::size_t len = utf8Length(text, k);
      if (len == 0) return;  // toml++ stops at (or before) the first malformed sequence
      if (k == 0 && text.substr(0, 3) == "\xEF\xBB\xBF") {
        k += 2;
        continue;
      }
      throw CaseError(source_name, line,
                      "TOML syntax error: a non-ASCII character outside a string or comment "
                      "(TOML allows them only inside quotes or after #)");
    }
    line_start = false;
    if (c == '[' || c == '{') ++depth;
    if ((c == ']' || c == '}') && depth > 0) --depth;
  }
}

}  // namespace

toml::table parseDocument(std::string_view text, const std::string& source_name) {
  refuseWhatTomlppAssumesAway(text, source_name);
  try {
    return toml::parse(text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    throw CaseError(source_name, static_cast<int>(e.source().begin.line),
                    "TOML syntax error: " + std::string(e.description()));
  }
}

std::string formatNumber(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  // "1e-04" -> "1e-4", "1e+20" -> "1e20": still exact, and valid TOML.
  if (const auto e = s.find('e'); e != std::string::npos) {
    std::size_t digits = e + 1;
    if (s[digits] == '+') s.erase(digits, 1);
    if (s[digits] == '-') ++digits;
    while (digits + 1 < s.size() && s[digits] == '0') s.erase(digits, 1);
  }
  return s;
}

std::string formatPoint(const Point2& p) {
  return "[" + formatNumber(p[0]) + ", " + formatNumber(p[1]) + "]";
}

std::string typeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "table";
    case toml::node_type::array:
      return "array";
    case toml::node_type::string:
      return "string";
    case toml::node_type::integer:
      return "integer";
    case toml::node_type::floating_point:
      return "float";
    case toml::node_type::boolean:
      return "boolean";
    case toml::node_type::date:
      return "date";
    case toml::node_type::time:
      return "time";
    case toml::node_type::date_time:
      return "date-time";
    default:
      return "nothing";
  }
}

int editDistance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size();
  const std::size_t m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

double toNumber(const toml::node& node, const std::string& path, const Origins& origins) {
  double v = 0.0;
  if (const auto* i = node.as_integer()) {
    v = static_cast<double>(i->get());
  } else if (const auto* f = node.as_floating_point()) {
    v = f->get();
  } else {
    origins.fail(&node, path + " must be a number, got " + typeName(node));
  }
  checkFinite(v, node, path, origins);
  return v;
}

Range coordinateRange() {
  return in(-kMaxCoordinate, kMaxCoordinate, "[]");
}

Point2 toPoint(const toml::node& node, const std::string& path, const Origins& origins) {
  return toPoint(node, path, origins, coordinateRange());
}

Point2 toPoint(const toml::node& node, const std::string& path, const Origins& origins,
               const Range& range) {
  const auto* a = node.as_array();
  if (!a)
    origins.fail(&node, path + " must be an array of 2 numbers [x, y], got " + typeName(node));
  if (a->size() != 2) {
    origins.fail(&node, path + " must be an array of 2 numbers [x, y], got an array of " +
                            std::to_string(a->size()) + " elements");
  }
  Point2 v{};
  for (std::size_t d = 0; d < 2; ++d) {
    const std::string element = path + "[" + std::to_string(d) + "]";
    v[d] = toNumber(*a->get(d), element, origins);
    checkRange(v[d], range, *a->get(d), element, origins);
  }
  return v;
}

// ---- TableReader --------------------------------------------------------------------------

TableReader::TableReader(const toml::table* table, std::string path, std::string title,
                         const Origins& origins)
    : table_(table), path_(std::move(path)), title_(std::move(title)), origins_(&origins) {}

void TableReader::expectKeys(const std::vector<std::string_view>& known,
                             const std::function<std::string(std::string_view)>& hint) const {
  if (!table_) return;
  // Report the first unknown key in document order (toml++ tables iterate sorted by key).
  const toml::node* first = nullptr;
  std::string first_key;
  auto position = [](const toml::node* n) {
    return std::make_tuple(n->source().begin.line, n->source().begin.column);
  };
  for (auto&& [key, node] : *table_) {
    if (std::find(known.begin(), known.end(), key.str()) != known.end()) continue;
    if (!first || position(&node) < position(first)) {
      first = &node;
      first_key = std::string(key.str());
    }
  }
  if (!first) return;

  std::string message;
  if (path_.empty() && first->is_table()) {
    message = "unknown table [" + first_key + "]";
  } else if (path_.empty() && first->is_array_of_tables()) {
    message = "unknown table [[" + first_key + "]]";
  } else {
    message = "unknown key " + inQuotes(first_key) + " in " + title_;
  }
  std::string extra = hint ? hint(first_key) : std::string();
  if (extra.empty()) {
    int best = 3;
    for (const auto k : known) {
      const int d = editDistance(first_key, k);
      if (d < best) {
        best = d;
        extra = "did you mean " + inQuotes(k) + "?";
      }
    }
  }
  if (!extra.empty()) message += " (" + extra + ")";
  origins_->fail(first, message);
}

std::string TableReader::path(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

const toml::node* TableReader::get(std::string_view key) const {
  return table_ ? table_->get(key) : nullptr;
}

const toml::node& TableReader::required(std::string_view key) const {
  const toml::node* node = get(key);
  if (!node) failHere("missing required key " + path(key));
  return *node;
}

double TableReader::number(std::string_view key, double fallback, const Range& range) const {
  const toml::node* node = get(key);
  if (!node) return fallback;
  const double v = toNumber(*node, path(key), *origins_);
  checkRange(v, range, *node, path(key), *origins_);
  return v;
}

double TableReader::requiredNumber(std::string_view key, const Range& range) const {
  required(key);
  return number(key, 0.0, range);
}

int TableReader::integer(std::string_view key, int fallback, int lo, int hi) const {
  const toml::node* node = get(key);
  if (!node) return fallback;
  const auto* i = node->as_integer();
  if (!i) fail(key, path(key) + " must be an integer, got " + typeName(*node));
  const std::int64_t v = i->get();
  if (v < lo || v > hi) {
    const std::string range = v < lo ? ">= " + std::to_string(lo) : "<= " + std::to_string(hi);
    fail(key, path(key) + " = " + std::to_string(v) + " must be " + range);
  }
  return static_cast<int>(v);
}

bool TableReader::boolean(std::string_view key, bool fallback) const {
  const toml::node* node = get(key);
  if (!node) return fallback;
  const auto* b = node->as_boolean();
  if (!b) fail(key, path(key) + " must be true or false, got " + typeName(*node));
  return b->get();
}

std::string TableReader::string(std::string_view key, const std::string& fallback) const {
  const toml::node* node = get(key);
  if (!node) return fallback;
  const auto* s = node->as_string();
  if (!s) fail(key, path(key) + " must be a string, got " + typeName(*node));
  return s->get();
}

std::string TableReader::requiredString(std::string_view key) const {
  required(key);
  return string(key, {});
}

std::string TableReader::choice(std::string_view key, const std::string& fallback,
                                const std::vector<std::string_view>& allowed) const {
  std::string v = string(key, fallback);
  if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
    fail(key, path(key) + " = " + inQuotes(v) + " is not one of " + quotedList(allowed));
  }
  return v;
}

Point2 TableReader::point(std::string_view key, const Point2& fallback, const Range& range) const {
  const toml::node* node = get(key);
  return node ? toPoint(*node, path(key), *origins_, range) : fallback;
}

Point2 TableReader::point(std::string_view key, const Point2& fallback) const {
  return point(key, fallback, coordinateRange());
}

Point2 TableReader::requiredPoint(std::string_view key) const {
  return toPoint(required(key), path(key), *origins_);
}

TableReader TableReader::subTable(std::string_view key) const {
  const toml::node* node = get(key);
  if (node && !node->is_table()) {
    fail(key, path(key) + " must be a table, got " + typeName(*node));
  }
  const std::string title = path_.empty() ? "[" + std::string(key) + "]" : path(key);
  return TableReader(node ? node->as_table() : nullptr, path(key), title, *origins_);
}

std::vector<TableReader> TableReader::tableArray(std::string_view key) const {
  std::vector<TableReader> out;
  const toml::node* node = get(key);
  if (!node) return out;
  const auto* a = node->as_array();
  const std::string p = path(key);
  if (!a) fail(key, p + " must be an array of tables ([[" + p + "]]), got " + typeName(*node));
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& element = *a->get(i);
    const std::string element_path = p + "." + std::to_string(i);
    if (!element.is_table()) {
      origins_->fail(&element, element_path + " must be a table, got " + typeName(element));
    }
    out.emplace_back(element.as_table(), element_path, "[[" + p + "]]", *origins_);
  }
  return out;
}

void TableReader::fail(std::string_view key, const std::string& message) const {
  const toml::node* node = get(key);
  origins_->fail(node ? node : table_, message);
}

void TableReader::failHere(const std::string& message) const {
  origins_->fail(table_, message);
}

}  // namespace greenmps::toml_reader
