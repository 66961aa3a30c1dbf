// --set KEY=VALUE: the parts of its key, its application to a TOML document (array elements
// by index or by name), and the overrides of elements [green_water] generates, which wait
// until the table is expanded (docs/case-format.md, "Overrides").
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "case/toml_reader.hpp"

namespace greenmps::toml_reader {

/// An array index of an override key: digits only ("3"); nullopt for anything else.
std::optional<std::size_t> parseIndex(std::string_view s);

/// The parts of the key of the override "dotted.key=VALUE" ({"dotted", "key"}). Throws
/// CaseError with FILE "--set TEXT" and line 0 when there is no '=' or a part is empty.
std::vector<std::string> overrideKey(const std::string& text);

/// The element of the array `a` that the key part `part` addresses: an index from 0, or the
/// table element whose `name` is `part`; nullopt when there is none.
std::optional<std::size_t> elementIndex(const toml::array& a, std::string_view part);

/// Applies the override "dotted.key=VALUE" to `root` and marks what it wrote in `origins`.
/// VALUE is TOML (text that does not parse is taken as a string); array elements are addressed
/// by index ("probe.0.radius") or by name ("probe.wall_right.region"); missing tables are
/// created. Throws CaseError with FILE "--set TEXT" and line 0.
void applyOverride(toml::table& root, const std::string& text, Origins& origins);

}  // namespace greenmps::toml_reader

namespace greenmps {

/// Whether the override `text` addresses by name ("probe.wall_a0.radius") an element of
/// [[fluid]], [[body]] or [[probe]] that `root` does not hold: it may be one that
/// [green_water] generates, known only once the table is expanded.
bool namesAbsentElement(const toml::table& root, const std::string& text);

/// Applies such an override to the document of the generated elements; fails, listing the
/// names of the file's and the generated elements, when none has that name.
void applyToGenerated(toml::table& generated_doc, const toml::table& root, const std::string& text,
                      toml_reader::Origins& generated_origins);

}  // namespace greenmps
