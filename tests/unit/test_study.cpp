// Study files: the matrix expansion (names, order, overrides) and its refusals.
#include <gtest/gtest.h>

#include <string>

#include "case_loader.hpp"
#include "study.hpp"

namespace greenmps {
namespace {

const std::string kBase = std::string(GREENMPS_SOURCE_DIR) + "/cases/green-water/c4-none.toml";

Study parse(const std::string& body) {
  return loadStudyFromString("[study]\nname = \"s\"\nbase = \"" + kBase + "\"\n" + body, "s.toml",
                             ".");
}

TEST(Study, ProductFirstAxisSlowestWithLabelsAndOverridesInOrder) {
  const Study s = parse(R"(set = ["time.end=0.5"]
[[matrix]]
set = ["green_water.resolution=16"]
[[matrix.axis]]
key = "green_water.h0"
values = [0.171, 0.3]
labels = ["c1", "c4"]
[[matrix.axis]]
key = "green_water.protection.length"
values = [0.04, 0.075]
)");
  ASSERT_EQ(s.members.size(), 4u);
  // Automatic labels of numbers: shortest text with '.' -> 'p'.
  EXPECT_EQ(s.members[0].name, "c1-0p04");
  EXPECT_EQ(s.members[1].name, "c1-0p075");
  EXPECT_EQ(s.members[2].name, "c4-0p04");
  EXPECT_EQ(s.members[3].name, "c4-0p075");
  const std::vector<std::string> expected = {
      "time.end=0.5", "green_water.resolution=16", "green_water.h0=0.3",
      "green_water.protection.length=0.075", "case.name=\"c4-0p075\""};
  EXPECT_EQ(s.members[3].overrides, expected);
  ASSERT_EQ(s.members[3].values.size(), 2u);
  EXPECT_EQ(s.members[3].values[0].first, "green_water.h0");
  EXPECT_EQ(s.members[3].values[0].second, "0.3");
  EXPECT_EQ(s.output.string(), "runs/s");
}

TEST(Study, TupleAxesSetSeveralKeysAndMatricesUnite) {
  const Study s = parse(R"([[matrix]]
[[matrix.axis]]
key = ["green_water.resolution", "time.step"]
values = [[16, 2.0e-4], [64, 1.0e-4]]
[[matrix]]
[[matrix.axis]]
key = "green_water.protection.type"
values = ["none"]
)");
  ASSERT_EQ(s.members.size(), 3u);
  EXPECT_EQ(s.members[0].name, "16");
  EXPECT_EQ(s.members[1].name, "64");
  EXPECT_EQ(s.members[2].name, "none");
  EXPECT_EQ(s.members[1].overrides[0], "green_water.resolution=64");
  EXPECT_EQ(s.members[1].overrides[1], "time.step=1e-4");
  EXPECT_EQ(s.members[2].overrides[0], "green_water.protection.type='none'");  // TOML literal
}

TEST(Study, MembersLoadAsTheBaseWithTheirOverrides) {
  const Study s = parse(R"([[matrix]]
[[matrix.axis]]
key = "green_water.h0"
values = [0.171]
labels = ["c1"]
)");
  const std::vector<CaseConfig> configs = loadMembers(s);
  ASSERT_EQ(configs.size(), 1u);
  const CaseConfig& c = configs[0];
  EXPECT_EQ(c.name, "c1");
  ASSERT_TRUE(c.green_water.has_value());
  EXPECT_DOUBLE_EQ(c.green_water->h0, 0.171);
}

TEST(Study, SelectionByGlob) {
  const Study s = parse(R"([[matrix]]
[[matrix.axis]]
key = "green_water.h0"
values = [0.171, 0.3]
labels = ["c1-none", "c4-none"]
)");
  EXPECT_EQ(selectMembers(s, {}).size(), 2u);
  EXPECT_EQ(selectMembers(s, {"c4-*"}), std::vector<std::size_t>{1});
  EXPECT_TRUE(selectMembers(s, {"c9*"}).empty());
}

TEST(Study, RefusalsNameTheLine) {
  try {
    parse("[[matrix]]\n[[matrix.axis]]\nkey = \"time.step\"\nvalues = [1e-4, 1e-4]\n");
    FAIL() << "duplicate member names accepted";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.file(), "s.toml");
    EXPECT_EQ(e.line(), 4);  // the [[matrix]] line
    EXPECT_NE(e.message().find("produced twice"), std::string::npos);
  }
  const Study bad = parse(R"([[matrix]]
[[matrix.axis]]
key = "green_water.h0"
values = [-1.0]
labels = ["neg"]
)");
  try {
    (void)loadMembers(bad);
    FAIL() << "invalid member accepted";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_NE(e.message().find("member neg:"), std::string::npos);
  }
}

}  // namespace
}  // namespace greenmps
