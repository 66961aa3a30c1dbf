// --set KEY=VALUE on a case: the key, the document, and the elements [green_water] generates.
#include "case/overrides.hpp"

#include <algorithm>
#include <utility>

#include "case/case_error.hpp"

namespace greenmps::toml_reader {

std::optional<std::size_t> parseIndex(std::string_view s) {
  if (s.empty() || s.size() > 9 ||
      !std::all_of(s.begin(), s.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
    return std::nullopt;
  }
  return static_cast<std::size_t>(std::stoul(std::string(s)));
}

std::optional<std::size_t> elementIndex(const toml::array& a, std::string_view part) {
  if (const auto index = parseIndex(part)) {
    if (*index < a.size()) return index;
    return std::nullopt;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto* t = a.get(i)->as_table();
    if (t && t->get_as<std::string>("name") && **t->get_as<std::string>("name") == part) return i;
  }
  return std::nullopt;
}

namespace {

/// Said of an override that looks like part of a value the shell cut up.
constexpr const char* kShellHint =
    ": the shell may have split the override at a space or expanded its braces; quote it "
    "whole, e.g. --set 'fluid.0.box = { min = [0, 0], max = [0.3, 0.6] }'";

}  // namespace

std::vector<std::string> overrideKey(const std::string& text) {
  auto fail = [&](const std::string& message) { throw CaseError("--set " + text, 0, message); };
  const auto eq = text.find('=');
  if (eq == std::string::npos) {
    fail("an override must be KEY=VALUE, e.g. time.end=0.5" +
         std::string(text.find_first_of("[]{},") != std::string::npos ? kShellHint : ""));
  }
  const std::string key = trim(std::string_view(text).substr(0, eq));
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (parts.back().empty()) fail("bad key " + inQuotes(key) + " in override");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

void applyOverride(toml::table& root, const std::string& text, Origins& origins) {
  const std::string where = "--set " + text;
  auto fail = [&](const std::string& message) { throw CaseError(where, 0, message); };
  const std::vector<std::string> parts = overrideKey(text);
  const std::size_t text_id = origins.addOverride(text);
  const std::string key = trim(std::string_view(text).substr(0, text.find('=')));
  const std::string value_text = trim(std::string_view(text).substr(text.find('=') + 1));

  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value_text, std::string_view("--set"));
  } catch (const toml::parse_error&) {
    parsed = toml::table{};
  }
  if (parsed.size() != 1 || !parsed.contains("v")) {
    // A bare word is a string (sum); text with brackets that is not TOML is most likely a
    // value the shell split at a space or whose braces it expanded.
    if (value_text.find_first_of("[]{}") != std::string::npos) {
      fail("the value " + inQuotes(value_text) + " is not TOML" + kShellHint);
    }
    parsed = toml::table{{"v", value_text}};
  }
  toml::node& value = *parsed.get("v");

  toml::node* current = &root;
  std::string path;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& part = parts[i];
    const bool last = i + 1 == parts.size();
    // Made only for a message: a copy each part would allocate the square of a long key.
    const std::size_t parent_length = path.size();
    auto parent = [&] { return parent_length ? path.substr(0, parent_length) : "the case"; };
    path += (path.empty() ? "" : ".") + part;
    toml::node* next = nullptr;
    if (auto* t = current->as_table()) {
      if (last) {
        value.visit([&](auto&& v) { t->insert_or_assign(part, std::forward<decltype(v)>(v)); });
      } else if (!t->contains(part)) {
        if (parseIndex(parts[i + 1]))
          fail("cannot set " + key + ": " + path + " is not in the case");
        t->insert(part, toml::table{});
        // A table the override brings into being is its doing: report what it lacks there.
        origins.markOverride(*t->get(part), text_id);
      }
      next = t->get(part);
    } else if (auto* a = current->as_array()) {
      const auto index = elementIndex(*a, part);
      if (!index && parseIndex(part)) {
        fail("cannot set " + key + ": " + parent() + " has " + std::to_string(a->size()) +
             " element(s), no index " + part);
      }
      if (!index && !a->is_array_of_tables()) {
        fail("cannot set " + key + ": " + parent() + " is an array, use an index");
      }
      if (!index) {
        fail("cannot set " + key + ": " + parent() + " has no element named " + inQuotes(part) +
             ": address an element by its name or by its index from 0");
      }
      if (last) {
        value.visit([&](auto&& v) {
          a->replace(a->cbegin() + static_cast<long>(*index), std::forward<decltype(v)>(v));
        });
      }
      next = a->get(*index);
    } else {
      const std::string type = typeName(*current);
      fail("cannot set " + key + ": " + parent() + (type[0] == 'i' ? " is an " : " is a ") + type +
           ", not a table");
    }
    current = next;
  }
  origins.markOverride(*current, text_id);
}

}  // namespace greenmps::toml_reader

namespace greenmps {

using toml_reader::inQuotes;
using toml_reader::Origins;

namespace {

/// The element names of [[key]] in `doc`, quoted, for a message: "\"a\", \"b\"".
std::string elementNames(const toml::table& doc, std::string_view key) {
  std::string names;
  if (const auto* a = doc.get_as<toml::array>(key)) {
    for (const toml::node& e : *a) {
      const auto* t = e.as_table();
      const auto name = t ? t->get_as<std::string>("name") : nullptr;
      if (name) names += (names.empty() ? "" : ", ") + inQuotes(**name);
    }
  }
  return names;
}

}  // namespace

void applyToGenerated(toml::table& generated_doc, const toml::table& root, const std::string& text,
                      Origins& generated_origins) {
  const std::vector<std::string> parts = toml_reader::overrideKey(text);
  const auto* a = generated_doc.get_as<toml::array>(parts[0]);
  if (!a || !toml_reader::elementIndex(*a, parts[1])) {
    std::string names = elementNames(generated_doc, parts[0]);
    const std::string file_names = elementNames(root, parts[0]);
    names += (names.empty() || file_names.empty() ? "" : ", ") + file_names;
    throw CaseError(
        "--set " + text, 0,
        "cannot set " + text.substr(0, text.find('=')) + ": there is no " + parts[0] + " named " +
            inQuotes(parts[1]) +
            (names.empty() ? " (the case has none)" : " (" + parts[0] + "s: " + names + ")"));
  }
  toml_reader::applyOverride(generated_doc, text, generated_origins);
}

bool namesAbsentElement(const toml::table& root, const std::string& text) {
  const std::vector<std::string> parts = toml_reader::overrideKey(text);
  if (parts.size() < 2 || toml_reader::parseIndex(parts[1])) return false;
  if (parts[0] != "fluid" && parts[0] != "body" && parts[0] != "probe") return false;
  const toml::node* node = root.get(parts[0]);
  if (!node) return true;
  const auto* a = node->as_array();
  // Something else than an array of tables: the file's own error comes first.
  if (!a || (!a->empty() && !a->is_array_of_tables())) return false;
  return !toml_reader::elementIndex(*a, parts[1]);
}

}  // namespace greenmps
