// The --set overrides (case/overrides.hpp): applied before validation, their errors naming the
// override, and array elements addressed by index or by name.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../case_texts.hpp"
#include "case/case_loader.hpp"

namespace greenmps {
namespace {

using test::kMinimal;
using test::kRich;

TEST(CaseLoader, OverridesAreAppliedBeforeValidation) {
  const CaseConfig c = loadCaseFromString(
      kRich, "rich.toml",
      {"time.end=0.5", "method.pressure_gradient=sum", "particles.spacing=2e-3",
       "physics.gravity=[0,-1]", "probe.2.radius=2.5", "fluid.1.velocity = [1, 0]",
       "case.description=bare words", "output.vtk=true", "fluid.0.box.max.1=0.25"});
  EXPECT_EQ(c.time.end, 0.5);
  EXPECT_EQ(c.method.pressure_gradient, PressureGradient::sum);
  EXPECT_EQ(c.particles.spacing, 2e-3);
  EXPECT_EQ(c.physics.gravity, (Point2{0.0, -1.0}));
  EXPECT_EQ(c.probes[2].radius, 2.5);
  EXPECT_EQ(c.fluids[1].velocity, (Point2{1.0, 0.0}));
  EXPECT_EQ(c.description, "bare words");
  EXPECT_TRUE(c.output.vtk);
  EXPECT_EQ(c.fluids[0].shape.max, (Point2{0.3, 0.25}));
  // A table that the file lacks is created.
  const CaseConfig m = loadCaseFromString(kMinimal, "m.toml", {"method.collision=koshizuka"});
  EXPECT_EQ(m.method.collision, Collision::koshizuka);
}

/// The error that loading kRich with `overrides` gives (at line 0, an override's), or
/// "no error".
std::string richOverrideError(const std::vector<std::string>& overrides) {
  try {
    loadCaseFromString(kRich, "rich.toml", overrides);
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 0);
    return e.what();
  }
  return "no error";
}

TEST(CaseLoader, OverrideErrorsNameTheOverride) {
  const auto what = richOverrideError;
  EXPECT_EQ(what({"time.end=abc"}), "--set time.end=abc:0: time.end must be a number, got string");
  EXPECT_EQ(what({"method.pressure_gradiant=sum"}),
            "--set method.pressure_gradiant=sum:0: unknown key \"pressure_gradiant\" in [method] "
            "(did you mean \"pressure_gradient\"?)");
  EXPECT_EQ(what({"method.pressure_gradient=minimum"}),
            "--set method.pressure_gradient=minimum:0: method.pressure_gradient = \"minimum\" is "
            "not one of \"difference\", \"min\", \"sum\", \"corrected\", \"corrected-min\"");
  EXPECT_EQ(what({"particles.spacing=-1"}),
            "--set particles.spacing=-1:0: particles.spacing = -1 must be > 0");
  EXPECT_EQ(what({"probe.3.radius=2"}),
            "--set probe.3.radius=2:0: unknown key \"radius\" in [[probe]] (used by type "
            "\"pressure\", not \"elevation\")");
  EXPECT_EQ(what({"time.end"}),
            "--set time.end:0: an override must be KEY=VALUE, e.g. time.end=0.5");
  EXPECT_EQ(
      what({"probe.9.radius=2"}),
      "--set probe.9.radius=2:0: cannot set probe.9.radius: probe has 6 element(s), no index 9");
  EXPECT_EQ(what({"time.end.x=1"}),
            "--set time.end.x=1:0: cannot set time.end.x: time.end is an integer, not a table");
  EXPECT_EQ(what({"fluid.0.box={min=[0,0],max=[2,0.3]}"}),
            "--set fluid.0.box={min=[0,0],max=[2,0.3]}:0: fluid \"reservoir\" extends outside "
            "the domain (x 0.00..2.00 vs -0.10..1.10)");
  EXPECT_EQ(what({"probe.1.region.min=[0,0]"}),
            "--set probe.1.region.min=[0,0]:0: missing required key probe.1.region.max");
  EXPECT_EQ(what({"body.5.name=x"}),
            "--set body.5.name=x:0: cannot set body.5.name: body has 2 element(s), no index 5");
  // Pieces of a value the shell split (at the space of "[1, 0]") or whose braces it expanded
  // ({min=[0,0],max=[1,1]} becomes four words) say so.
  const std::string hint =
      ": the shell may have split the override at a space or expanded its braces; quote it "
      "whole, e.g. --set 'fluid.0.box = { min = [0, 0], max = [0.3, 0.6] }'";
  EXPECT_EQ(what({"fluid.1.velocity=[1,"}),
            "--set fluid.1.velocity=[1,:0: the value \"[1,\" is not TOML" + hint);
  EXPECT_EQ(what({"0]"}), "--set 0]:0: an override must be KEY=VALUE, e.g. time.end=0.5" + hint);
  EXPECT_EQ(what({"fluid.0.box=min=[0"}),
            "--set fluid.0.box=min=[0:0: the value \"min=[0\" is not TOML" + hint);
  // With several overrides, the one that is wrong is named.
  EXPECT_EQ(what({"time.end=0.5", "method.re_small=1"}),
            "--set method.re_small=1:0: method.re_small = 1 must be >= 1.5");
}

TEST(CaseLoader, OverridesAddressElementsByName) {
  // By name, as by index: probe 2 is "pressure_c0", fluid 1 "downstream".
  const CaseConfig c = loadCaseFromString(
      kRich, "rich.toml", {"probe.pressure_c0.radius=2.5", "fluid.downstream.velocity=[1,0]"});
  EXPECT_EQ(c.probes[2].radius, 2.5);
  EXPECT_EQ(c.fluids[1].velocity, (Point2{1.0, 0.0}));
  // A renamed element answers to its new name in the overrides that follow.
  const CaseConfig r =
      loadCaseFromString(kRich, "rich.toml", {"probe.front.name=surge", "probe.surge.type=front"});
  EXPECT_EQ(r.probes[5].name, "surge");
  const auto what = richOverrideError;
  // The value is checked as the file's would be, and the message uses the name given.
  EXPECT_EQ(what({"probe.pressure_c0.radius=-1"}),
            "--set probe.pressure_c0.radius=-1:0: probe.2.radius = -1 must be > 0");
  // A name that no element has lists the names there are.
  EXPECT_EQ(what({"probe.c0.radius=2"}),
            "--set probe.c0.radius=2:0: cannot set probe.c0.radius: there is no probe named "
            "\"c0\" (probes: \"deck_b0\", \"wall_a0\", \"pressure_c0\", \"wave_wp0\", "
            "\"volume_r0\", \"front\")");
  // An array of numbers has no names.
  EXPECT_EQ(what({"fluid.0.box.max.y=1"}),
            "--set fluid.0.box.max.y=1:0: cannot set fluid.0.box.max.y: fluid.0.box.max is an "
            "array, use an index");
}

}  // namespace
}  // namespace greenmps
