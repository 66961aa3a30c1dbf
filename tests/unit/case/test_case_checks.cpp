// The case loader's cross-checks (case/case_checks.hpp): a fluid inside its tank and the domain,
// and the hexagonal packing's boxes of one row lattice, each refused at its line.
#include <string>

#include <gtest/gtest.h>

#include "../case_texts.hpp"
#include "case/case_loader.hpp"
#include "case/case_writer.hpp"

namespace greenmps {
namespace {

using test::doc;
using test::expectEqualCases;
using test::kMinimal;
using test::loadError;

TEST(CaseLoader, FluidMustLieInsideTheTankAndDomain) {
  const std::string tank = doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
[time]
step = 1e-4
end = 0.1
[[body]]
name = "tank"
tank = { min = [0, 0], max = [0.5, 0.45] }
[[fluid]]
name = "water"
)");
  EXPECT_CASE_ERROR(tank + "box = { min = [0, 0], max = [0.6, 0.3] }\n",
                    "case.toml:13: fluid \"water\" extends outside the tank \"tank\" "
                    "(x 0.00..0.60 vs 0.00..0.50)");
  EXPECT_CASE_ERROR(tank + "polygon = [[0.1, 0], [0.4, 0], [0.2, 0.5]]\n",
                    "case.toml:13: fluid \"water\" extends outside the tank \"tank\" "
                    "(y 0.00..0.50 vs 0.00..0.45)");
  // Flush with the walls is inside; a difference beyond the tolerance shows more decimals.
  EXPECT_NO_THROW(loadCaseFromString(tank + "box = { min = [0, 0], max = [0.5, 0.3] }\n", "t"));
  EXPECT_CASE_ERROR(tank + "box = { min = [0, 0], max = [0.5001, 0.3] }\n",
                    "case.toml:13: fluid \"water\" extends outside the tank \"tank\" "
                    "(x 0.0000..0.5001 vs 0.0000..0.5000)");
  // Inside the union of two tanks: each fluid in one of them.
  EXPECT_NO_THROW(loadCaseFromString(
      tank + "box = { min = [0, 0], max = [0.5, 0.3] }\n[[body]]\nname = \"t2\"\n"
             "tank = { min = [1, 0], max = [2, 1] }\n[[fluid]]\nname = \"w2\"\n"
             "box = { min = [1.2, 0], max = [1.8, 0.5] }\n",
      "t"));
  EXPECT_CASE_ERROR(kMinimal + "[domain]\nmin = [0, 0]\nmax = [1, 0.4]\n",
                    "case.toml:10: fluid \"water\" extends outside the domain "
                    "(y 0.00..0.50 vs 0.00..0.40)");
  EXPECT_CASE_ERROR(kMinimal + "[domain]\nmin = [0, 0]\n",
                    "case.toml:12: domain.min and domain.max must be given together");
}

// particles.packing = "hexagonal" (geometry.hpp, fitHexagonalRows): boxes only, that no body
// reaches into, each with the rows of the first, since pnd0 and λ0 are summed over one lattice.
TEST(CaseLoader, HexagonalPackingNeedsBoxesOfOneRowLattice) {
  const std::string head = doc(R"(
[case]
name = "t"
[particles]
spacing = 0.004
packing = "hexagonal"
[time]
step = 1e-4
end = 0.1
[[body]]
name = "tank"
tank = { min = [0, 0], max = [0.5, 0.2] }
[[fluid]]
name = "water"
)");  // lines 1-13
  const std::string water = head + "box = { min = [0, 0], max = [0.5, 0.12] }\n";
  EXPECT_EQ(loadCaseFromString(water, "t").particles.packing, "hexagonal");
  EXPECT_EQ(loadCaseFromString(kMinimal, "t").particles.packing, "square");
  EXPECT_CASE_ERROR("[case]\nname = \"t\"\n[particles]\nspacing = 0.01\npacking = \"hex\"\n",
                    "case.toml:5: particles.packing = \"hex\" is not one of \"square\", "
                    "\"hexagonal\"");
  EXPECT_CASE_ERROR(head + "polygon = [[0.1, 0], [0.4, 0], [0.2, 0.1]]\n",
                    "case.toml:14: fluid \"water\" is a polygon: particles.packing = "
                    "\"hexagonal\" fills boxes only; give it as a box, or use particles.packing "
                    "= \"square\"");
  // A side off the lattice lines, where the walls' faces are built, would put the rows closer
  // to a wall than a/2 + l0/2.
  EXPECT_CASE_ERROR(head + "box = { min = [0, 0], max = [0.5, 0.1221] }\n",
                    "case.toml:14: fluid \"water\": its side y = 0.1221 m is not on a multiple of "
                    "l0 = 0.004 m, where bodies' faces are built; the hexagonal rows keep a/2 and "
                    "h/2 from the walls only when the box's sides are there: move it to 0.124 m, "
                    "or use particles.packing = \"square\"");
  // One l0 square: one column and one row, a = h = l0, h/a = 1.
  EXPECT_CASE_ERROR(head + "box = { min = [0, 0], max = [0.004, 0.004] }\n",
                    "case.toml:14: fluid \"water\" fits hexagonal rows a = 1 l0 apart and h = 1 "
                    "l0, more than 10 % from the regular hexagon's (a = 1.0746 l0, h = 0.9306 l0, "
                    "h/a = 0.866): make it larger, or use particles.packing = \"square\"");
  EXPECT_CASE_ERROR(water +
                        "[[body]]\nname = \"block\"\nbox = { min = [0.2, 0.1], max = [0.3, "
                        "0.15] }\n",
                    "case.toml:14: body \"block\" (line 17) reaches into fluid \"water\": "
                    "particles.packing = \"hexagonal\" fills boxes that no body reaches into; "
                    "move the body out of the box or split the box, or use particles.packing = "
                    "\"square\"");
  // Touching the box is not reaching into it.
  EXPECT_NO_THROW(loadCaseFromString(
      water + "[[body]]\nname = \"block\"\nbox = { min = [0.2, 0.12], max = [0.3, 0.16] }\n", "t"));
  // The first box's rows: 116 columns a = 0.5/116 m apart, 32 rows h = 0.12/32 m apart. A
  // 0.3 m box gets 70 columns of 0.3/70 m; no width near it on the lattice lines fits a (only
  // multiples of 116 a do), so the message proposes the first box's size.
  const std::string second = water + "[[fluid]]\nname = \"w2\"\n";
  const std::string wrong =
      loadError(second + "box = { min = [0, 0.14], max = [0.3, 0.16] }\n").what();
  EXPECT_EQ(wrong.rfind("case.toml:17: fluid \"w2\" gets hexagonal rows a = 0.00428571 m apart "
                        "and h = 0.004 m, fluid \"water\" (line 12) a = 0.00431034 m",
                        0),
            0u)
      << wrong;
  EXPECT_NE(wrong.find("give it the first fluid's size (0.5 m by 0.12 m)"), std::string::npos)
      << wrong;
  // Boxes that meet or overlap: their rows would not join into one lattice.
  EXPECT_CASE_ERROR(second + "box = { min = [0.2, 0.12], max = [0.3, 0.16] }\n",
                    "case.toml:17: fluid \"w2\" meets fluid \"water\" (line 12): the hexagonal "
                    "rows fill each box on its own, and the rows of boxes that meet or overlap do "
                    "not join into one lattice; make them one box or keep them apart, or use "
                    "particles.packing = \"square\"");
  // Written and read back.
  const CaseConfig c = loadCaseFromString(water, "t");
  EXPECT_NE(caseToToml(c).find("\npacking = \"hexagonal\"\n"), std::string::npos);
  expectEqualCases(c, loadCaseFromString(caseToToml(c), "as-run.toml"));
}

}  // namespace
}  // namespace greenmps
