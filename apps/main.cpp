// greenmps command line: run and check a case (SPEC §7).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "case_loader.hpp"
#include "geometry.hpp"
#include "kernel.hpp"
#include "output.hpp"
#include "run.hpp"
#include "version.hpp"

namespace {

std::string joinArgs(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) {
    if (i) s += ' ';
    s += argv[i];
  }
  return s;
}

int runVerb(const std::string& case_path, const std::vector<std::string>& overrides,
            const std::string& out, int threads, const std::string& command_line) {
  const greenmps::CaseConfig config = greenmps::loadCase(case_path, overrides);
  greenmps::RunOptions options;
  options.out_dir =
      out.empty() ? std::filesystem::path("runs") / config.name : std::filesystem::path(out);
  options.threads = threads;
  options.command_line = command_line;
  std::fprintf(stderr, "greenmps %s: running %s into %s\n", greenmps::kVersion, case_path.c_str(),
               options.out_dir.string().c_str());
  const greenmps::RunSummary s = greenmps::runCase(config, options);
  std::fprintf(stderr,
               "%s: %ld steps, %.4f s simulated in %.1f s wall, %.3g particle-steps/s (%zu "
               "particles)\n",
               s.status.c_str(), s.steps, s.simulated_time, s.wall_seconds,
               s.particle_steps_per_second, s.particles);
  if (s.status != "completed") {
    std::fprintf(stderr, "greenmps: run %s: %s (see %s)\n", s.status.c_str(), s.reason.c_str(),
                 (options.out_dir / "log.txt").string().c_str());
    return s.status == "interrupted" ? 130 : 3;
  }
  return 0;
}

/// Draws DIR/geometry.png with tools/plot_geometry.py (Debian python3 + matplotlib + vtk).
/// Returns the path, or "" with a warning when the picture could not be made.
std::string plotGeometry(const std::filesystem::path& dir) {
  const char* env_python = std::getenv("GREENMPS_PYTHON");
  const std::string python = env_python ? env_python : "/usr/bin/python3";
  const std::filesystem::path script =
      std::filesystem::path(greenmps::kSourceDir) / "tools" / "plot_geometry.py";
  if (!std::filesystem::exists(script)) {
    std::fprintf(stderr, "greenmps: warning: %s not found: no geometry picture\n",
                 script.string().c_str());
    return "";
  }
  const std::string cmd = "'" + python + "' -B '" + script.string() + "' '" + dir.string() + "'";
  if (std::system(cmd.c_str()) != 0) {
    std::fprintf(stderr,
                 "greenmps: warning: the geometry picture failed (%s); install python3-matplotlib "
                 "and python3-vtk9 (scripts/install-deps.sh)\n",
                 cmd.c_str());
    return "";
  }
  return (dir / "geometry.png").string();
}

int checkVerb(const std::string& case_path, const std::vector<std::string>& overrides,
              const std::string& out) {
  const greenmps::CaseConfig config = greenmps::loadCase(case_path, overrides);
  const greenmps::Particles<2> p = greenmps::buildParticles(config);
  const greenmps::ParticleCounts c = greenmps::countParticles(p);
  const double l0 = config.particles.spacing;
  const auto small = greenmps::latticeConstants<2>(config.method.re_small * l0, l0);
  const auto large = greenmps::latticeConstants<2>(config.method.re_large * l0, l0);
  const long steps = static_cast<long>(config.time.end / config.time.step + 0.5);
  std::printf("case: %s (%s)\n", config.name.c_str(), case_path.c_str());
  std::printf("particles: total=%zu fluid=%zu wall=%zu dummy=%zu\n", c.total, c.fluid, c.wall,
              c.dummy);
  std::printf("spacing: l0=%.6g m  r_e small=%.3g l0 large=%.3g l0\n", l0, config.method.re_small,
              config.method.re_large);
  std::printf("lattice: pnd0 small=%.4f large=%.4f  lambda0 large=%.4f l0^2\n", small.pnd0,
              large.pnd0, large.lambda0 / (l0 * l0));
  std::printf("time: dt=%.4g s end=%.4g s steps=%ld (fixed dt)\n", config.time.step,
              config.time.end, steps);
  std::printf("bodies: %zu  fluids: %zu  probes: %zu\n", config.bodies.size(), config.fluids.size(),
              config.probes.size());
  const std::filesystem::path dir =
      out.empty() ? std::filesystem::path("runs") / config.name : std::filesystem::path(out);
  std::filesystem::create_directories(dir);
  greenmps::writeVtu<2>(dir / "initial.vtu", p, 0.0);
  {
    std::ofstream toml(dir / "case.toml");
    toml << greenmps::caseToToml(config);
  }
  std::printf("initial state: %s\n", (dir / "initial.vtu").string().c_str());
  const std::string png = plotGeometry(dir);
  if (!png.empty()) std::printf("geometry picture: %s\n", png.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"greenmps: MPS solver for green water on fixed structures"};
  app.set_version_flag("--version",
                       std::string(greenmps::kVersion) + " (" + greenmps::kGitCommit + ")");
  app.require_subcommand(1);

  std::string case_path, out;
  std::vector<std::string> overrides;
  int threads = 0;

  CLI::App* run = app.add_subcommand("run", "run a case into a run folder");
  run->add_option("case", case_path, "case file (TOML)")->required();
  run->add_option("--out", out, "run folder (default runs/<case name>)");
  run->add_option("--threads", threads, "OpenMP threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  run->add_option("--set", overrides, "override a case key: KEY=VALUE (dotted TOML path)");

  CLI::App* check = app.add_subcommand("check", "validate a case and write its initial state");
  check->add_option("case", case_path, "case file (TOML)")->required();
  check->add_option("--out", out, "folder for the initial state (default runs/<case name>)");
  check->add_option("--set", overrides, "override a case key: KEY=VALUE (dotted TOML path)");

  CLI11_PARSE(app, argc, argv);
  try {
    if (run->parsed()) return runVerb(case_path, overrides, out, threads, joinArgs(argc, argv));
    if (check->parsed()) return checkVerb(case_path, overrides, out);
  } catch (const greenmps::CaseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const greenmps::GeometryError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "greenmps: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
