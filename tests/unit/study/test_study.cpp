// Study files (study/study.hpp): the matrix expansion (names, order, overrides) and its
// refusals, the members as loaded and described, selection, progress and launches.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "case/case_loader.hpp"
#include "case/case_writer.hpp"
#include "study/study.hpp"

namespace greenmps {
namespace {

namespace fs = std::filesystem;

const std::string kBase = std::string(GREENMPS_SOURCE_DIR) + "/cases/green-water/c4-none.toml";

Study parse(const std::string& body) {
  return loadStudyFromString("[study]\nname = \"s\"\nbase = \"" + kBase + "\"\n" + body, "s.toml",
                             ".");
}

// The progress line's share of a member done: simulated time over the end, with a settling
// before t = 0 counted as done once the log has a step line (hand values: 6 s of settling
// and 0.5 s of a 2 s run are 6.5 of 8 s).
// While a member settles, its log's "# settling: t = T s" notes are its progress (T < 0); the
// step lines after t = 0 take over.
TEST(Study, LoggedTimeReadsTheSettlingNotesThenTheSteps) {
  const fs::path dir = fs::temp_directory_path() / "greenmps-test-logged-time";
  fs::create_directories(dir);
  const fs::path log = dir / "log.txt";
  EXPECT_EQ(loggedTime(dir / "none.txt"), 0.0);
  {
    std::ofstream out(log);
    out << "# greenmps run of case.toml\n# columns: step time[s] dt[s]\n";
  }
  EXPECT_EQ(loggedTime(log), 0.0);
  {
    std::ofstream out(log, std::ios::app);
    out << "# settling: t = -4.5 s, step 7500 of 30000\n"
        << "# settling: t = -2.25 s, step 18750 of 30000\n";
  }
  EXPECT_EQ(loggedTime(log), -2.25);
  {
    std::ofstream out(log, std::ios::app);
    out << "# settled for 6 s before t = 0 (30000 steps, ...)\n"
        << "1 2.000000e-04 2.000000e-04 12 5e-09 3900 120 1e-03 1e-04\n";
  }
  EXPECT_EQ(loggedTime(log), 2e-4);
  fs::remove_all(dir);
}

TEST(Study, DoneFractionCountsTheSettlingOnceTheRunHasStarted) {
  CaseConfig c;
  c.time.step = 1e-3;
  c.time.end = 2.0;
  EXPECT_EQ(doneFraction(c, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(doneFraction(c, 0.5), 0.25);
  EXPECT_EQ(doneFraction(c, 3.0), 1.0);
  c.settle.time = 6.0;
  EXPECT_EQ(doneFraction(c, 0.0), 0.0);                // no note yet, or not started: not known
  EXPECT_DOUBLE_EQ(doneFraction(c, -4.5), 1.5 / 8.0);  // settling: its note at t = -4.5 s
  EXPECT_DOUBLE_EQ(doneFraction(c, 0.5), 6.5 / 8.0);
  EXPECT_EQ(doneFraction(c, 2.0), 1.0);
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
      // NOLINTNEXTLINE(bugprone-suspicious-missing-comma): one argument over two lines
      "case.description=\"study s, member c4-0p075: green_water.h0=0.3, "
      "green_water.protection.length=0.075 (with time.end=0.5, green_water.resolution=16)\"",
      "time.end=0.5",
      "green_water.resolution=16",
      "green_water.h0=0.3",
      "green_water.protection.length=0.075",
      "case.name=\"c4-0p075\""};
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
  // overrides[0] is the member's description.
  EXPECT_EQ(s.members[1].overrides[1], "green_water.resolution=64");
  EXPECT_EQ(s.members[1].overrides[2], "time.step=1e-4");
  EXPECT_EQ(s.members[2].overrides[1], "green_water.protection.type='none'");  // TOML literal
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

TEST(Study, EachMemberIsDescribedByItsOwnValuesUnlessTheStudySetsADescription) {
  // The base case's description names the base's configuration; a member's says what the
  // member is. A description the study file sets (study or matrix `set`) is the user's: it wins.
  const Study s = parse(R"([[matrix]]
[[matrix.axis]]
key = "green_water.h0"
values = [0.171]
labels = ["c1"]
[[matrix]]
set = ["case.description='my \"own\" words'"]
[[matrix.axis]]
key = "green_water.h0"
values = [0.3]
labels = ["c4"]
)");
  const std::vector<CaseConfig> configs = loadMembers(s);
  ASSERT_EQ(configs.size(), 2u);
  EXPECT_EQ(configs[0].description, "study s, member c1: green_water.h0=0.171");
  EXPECT_EQ(configs[1].description, "my \"own\" words");
  // A matrix's sets are part of what the member is: named after its axis values.
  const Study t = parse(R"([[matrix]]
set = ["green_water.deck_height=0.125", "time.courant_action='adapt'"]
[[matrix.axis]]
key = "green_water.h0"
values = [0.3]
labels = ["c4"]
)");
  EXPECT_EQ(loadMembers(t)[0].description,
            "study s, member c4: green_water.h0=0.3 (with green_water.deck_height=0.125, "
            "time.courant_action='adapt')");
}

TEST(Study, AMemberFolderOfAnotherDescriptionIsTheSameCase) {
  // Folders run before members had their own description hold the base's: still complete.
  // A changed physical key is still a different case.
  const fs::path out = fs::temp_directory_path() / "greenmps-test-study-description";
  const Study s = parse("output = \"" + out.string() + R"("
[[matrix]]
[[matrix.axis]]
key = "green_water.h0"
values = [0.171]
labels = ["c1"]
)");
  ASSERT_EQ(s.output, out);
  const std::vector<CaseConfig> configs = loadMembers(s);
  const fs::path dir = memberFolder(s, s.members[0]);
  fs::remove_all(s.output);
  fs::create_directories(dir);
  CaseConfig old = configs[0];
  old.description = "Green water C4, no protection, h1/l0 = 32";
  std::ofstream(dir / "case.toml") << caseToToml(old);
  std::ofstream(dir / "provenance.json") << R"({"status": "completed"})";
  EXPECT_EQ(memberState(s, s.members[0], configs[0]), MemberState::complete);
  // Other checkpoint intervals change no number (a resume accepts them too): the same case.
  old.time.checkpoint_interval = 0.123;
  old.time.checkpoint_wall_interval = 42.0;
  std::ofstream(dir / "case.toml") << caseToToml(old);
  EXPECT_EQ(memberState(s, s.members[0], configs[0]), MemberState::complete);
  old.time.end = 1.0;
  std::ofstream(dir / "case.toml") << caseToToml(old);
  EXPECT_EQ(memberState(s, s.members[0], configs[0]), MemberState::changed);
  fs::remove_all(s.output);
}

TEST(Study, AMemberThatCannotBeStartedStopsTheLaunchesAndIsLeftToRun) {
  // posix_spawn of a binary that is not there (as while it is being rebuilt): an error
  // naming it and the members not started, whose folders stay "to run" in study.json.
  const fs::path out = fs::temp_directory_path() / "greenmps-test-study-spawn";
  const Study s = parse("output = \"" + out.string() + R"("
set = ["green_water.resolution=16", "time.end=0.001"]
[[matrix]]
[[matrix.axis]]
key = "green_water.h0"
values = [0.171, 0.3]
labels = ["c1", "c4"]
)");
  fs::remove_all(out);
  StudyOptions options;
  options.executable = (out / "no-such-greenmps").string();
  options.report = false;
  try {
    runStudy(s, options);
    ADD_FAILURE() << "runStudy returned";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot start " + options.executable), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("(2 member(s) not started)"), std::string::npos)
        << e.what();
  }
  std::ifstream manifest(out / "study.json");
  const std::string text((std::istreambuf_iterator<char>(manifest)), {});
  EXPECT_EQ(text.find("\"failed\""), std::string::npos) << text;
  fs::remove_all(out);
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
