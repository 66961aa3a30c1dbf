// The TOML reader's document parse (case/toml_reader.hpp): the headers toml++ would assume
// valid are refused at their line first, valid documents with brackets at a line start pass.
#include <string>

#include <gtest/gtest.h>

#include "case/case_error.hpp"
#include "case/toml_reader.hpp"

namespace greenmps {
namespace {

TEST(ParseDocument, HeadersToml3AssumesValidAreRefusedFirst) {
  // toml++ 3.3.0 assumes these away (undefined behaviour, marzer/tomlplusplus#301): the
  // pre-scan refuses them at their line.
  for (const char* text : {"a = 1\n\n[[=\n", "[[[1]]]\n", "[ =]\n", "x = 1\n[[\n"}) {
    try {
      toml_reader::parseDocument(text, "t.toml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const CaseError& e) {
      EXPECT_NE(e.message().find("expected bare key starting character"), std::string::npos);
    }
  }
  try {
    toml_reader::parseDocument("a = 1\n\n[[=\n", "t.toml");
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 3);
  }
}

TEST(ParseDocument, ValidDocumentsWithBracketsAtLineStartPass) {
  // Arrays of arrays and of inline tables, brackets in strings and comments, quoted and
  // spaced header keys: valid TOML the pre-scan must leave to the parser.
  const char* text = R"(v = [
  [1, 2],
  [[3], [4]],
  [{ a = 1 }],
]
s = """
[[= not a header
[ neither"""
l = '''
[[['''
t = "[[="   # [[= in a comment
[ "quoted key" ]
[[ arr ]]
[[ 'lit' ]]
[a.b]
)";
  const toml::table t = toml_reader::parseDocument(text, "t.toml");
  EXPECT_EQ(t["v"].as_array()->size(), 3u);
  EXPECT_EQ(t["t"].value<std::string>().value_or(""), "[[=");
}

}  // namespace
}  // namespace greenmps
