// The case writer (case/case_writer.hpp): caseToToml round trips exactly and writes the defaults,
// [settle], surface_band and ppe_laplacian only when on, and methodChanges lists the changed keys.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../case_texts.hpp"
#include "case/case_loader.hpp"
#include "case/case_writer.hpp"

namespace greenmps {
namespace {

using test::expectEqualCases;
using test::kMinimal;
using test::kRich;

TEST(CaseLoader, CaseToTomlRoundTripsExactly) {
  CaseConfig c = loadCaseFromString(kRich, "rich.toml");
  // Doubles with no short decimal form, and text that needs escaping.
  c.time.step = 1.0 / 3.0 * 1e-4;
  c.particles.jitter = 0.1 / 3.0;
  c.particles.jitter_seed = 2147483647;
  c.physics.gravity = {0.1 + 0.2, -9.81 * 1.0000001};
  c.physics.density = 1001.0;
  c.fluids[1].velocity = {-0.0, 5e-324};
  c.description = "quote \" backslash \\ tab \t newline \n unicode \xc3\xa9 \x01";
  const std::string text = caseToToml(c);
  const CaseConfig back = loadCaseFromString(text, "as-run.toml");
  expectEqualCases(c, back);
  EXPECT_EQ(std::signbit(back.fluids[1].velocity[0]), true);
  // Shortest form: what the user wrote comes back as written.
  EXPECT_NE(text.find("\nspacing = 0.001875\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\ndensity = 1001.0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nppe_tolerance = 1e-9\n"), std::string::npos) << text;
  // Serialising the re-read case gives the same text.
  EXPECT_EQ(caseToToml(back), text);
}

TEST(CaseLoader, CaseToTomlWritesDefaults) {
  const CaseConfig c = loadCaseFromString(kMinimal, "min.toml");
  const std::string text = caseToToml(c);
  for (const char* key :
       {"wall_layers = 3", "courant_action = \"warn\"", "re_large = 4.0",
        "ppe_max_iterations = 2000", "max_outside_fraction = 0.01", "log_every_step = true",
        "gravity = [0.0, -9.81]", "packing = \"square\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key << " missing from\n" << text;
  }
  EXPECT_EQ(text.find("[domain]\nmin"), std::string::npos);  // no bounds were given
  expectEqualCases(c, loadCaseFromString(text, "as-run.toml"));
}

// [settle] is off by default and then absent from the case as run (so that the cases of earlier
// versions read as the same case); when on, it is written and read back, and its time becomes
// whole steps of time.step.
TEST(CaseLoader, SettleIsWrittenOnlyWhenOnAndCountsWholeSteps) {
  const CaseConfig off = loadCaseFromString(kMinimal, "min.toml");
  EXPECT_EQ(off.settle.time, 0.0);
  EXPECT_EQ(off.settleSteps(), 0);
  EXPECT_EQ(caseToToml(off).find("[settle]"), std::string::npos);

  const CaseConfig on =
      loadCaseFromString(kMinimal, "min.toml", {"settle.time=0.00104", "settle.damping_time=0.3"});
  EXPECT_EQ(on.settle.damping_time, 0.3);
  // At the minimal case's step of 1e-4 s: 10.4 steps are 10, 10.6 are 11.
  EXPECT_EQ(on.settleSteps(), 10);
  EXPECT_EQ(loadCaseFromString(kMinimal, "min.toml", {"settle.time=0.00106"}).settleSteps(), 11);
  const std::string text = caseToToml(on);
  EXPECT_NE(text.find("[settle]\ntime = 0.00104\ndamping_time = 0.3\n"), std::string::npos) << text;
  expectEqualCases(on, loadCaseFromString(text, "as-run.toml"));

  // A settling shorter than half a step still takes one.
  EXPECT_EQ(loadCaseFromString(kMinimal, "min.toml", {"settle.time=1e-12"}).settleSteps(), 1);

  // free_time: the last whole steps undamped, written only when on; unused without settling.
  EXPECT_EQ(on.settleDampedSteps(), 10);
  EXPECT_EQ(text.find("free_time"), std::string::npos);
  const CaseConfig part =
      loadCaseFromString(kMinimal, "min.toml", {"settle.time=0.00104", "settle.free_time=0.00031"});
  EXPECT_EQ(part.settleSteps(), 10);
  EXPECT_EQ(part.settleDampedSteps(), 7);  // 3.1 free steps are 3
  const std::string part_text = caseToToml(part);
  EXPECT_NE(part_text.find("damping_time = 0.2\nfree_time = 0.00031\n"), std::string::npos)
      << part_text;
  expectEqualCases(part, loadCaseFromString(part_text, "as-run.toml"));
  EXPECT_EQ(loadCaseFromString(kMinimal, "min.toml", {"settle.free_time=5"}).settleSteps(), 0);
}

// check's method line: the keys that differ from Method{}, as the case as run writes them,
// in its order; none for the defaults.
TEST(CaseLoader, MethodChangesListTheKeysOffTheirDefaults) {
  EXPECT_TRUE(methodChanges(Method{}).empty());
  EXPECT_TRUE(methodChanges(loadCaseFromString(kMinimal, "min.toml").method).empty());
  const CaseConfig c = loadCaseFromString(
      kMinimal, "min.toml", {"method.pressure_gradient=min", "method.surface_band=0.015"});
  EXPECT_EQ(methodChanges(c.method),
            (std::vector<std::string>{"pressure_gradient = \"min\"", "surface_band = 0.015"}));
}

// method.surface_band, like [settle], is written into the run's case.toml only when on (an
// earlier run folder reads as the same case), and reads back as written.
TEST(CaseLoader, SurfaceBandIsWrittenOnlyWhenOn) {
  const CaseConfig off = loadCaseFromString(kMinimal, "min.toml");
  EXPECT_EQ(off.method.surface_band, 0.0);
  EXPECT_EQ(caseToToml(off).find("surface_band"), std::string::npos);
  const CaseConfig on = loadCaseFromString(kMinimal, "min.toml", {"method.surface_band=0.015"});
  const std::string text = caseToToml(on);
  EXPECT_NE(text.find("\nsurface_band = 0.015\n"), std::string::npos) << text;
  expectEqualCases(on, loadCaseFromString(text, "as-run.toml"));
}

TEST(CaseLoader, PpeLaplacianIsWrittenOnlyWhenNotTheStandard) {
  const CaseConfig off = loadCaseFromString(kMinimal, "min.toml");
  EXPECT_EQ(off.method.ppe_laplacian, PpeLaplacian::standard);
  EXPECT_EQ(caseToToml(off).find("ppe_laplacian"), std::string::npos);
  const CaseConfig on =
      loadCaseFromString(kMinimal, "min.toml", {"method.ppe_laplacian=\"higher-order\""});
  const std::string text = caseToToml(on);
  EXPECT_NE(text.find("\nppe_laplacian = \"higher-order\"\n"), std::string::npos) << text;
  expectEqualCases(on, loadCaseFromString(text, "as-run.toml"));
  try {
    loadCaseFromString(kMinimal, "min.toml", {"method.ppe_laplacian=\"hl\""});
    FAIL() << "expected a CaseError";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("\"standard\", \"higher-order\""), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace greenmps
