// greenmps command line: run and check a case (SPEC §7).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "case/case_loader.hpp"
#include "case/case_writer.hpp"
#include "case/geometry.hpp"
#include "case/toml_reader.hpp"
#include "mps/kernel.hpp"
#include "mps/parallel.hpp"
#include "run/bench.hpp"
#include "run/checkpoint.hpp"
#include "run/estimate.hpp"
#include "run/probes.hpp"
#include "run/resume.hpp"
#include "run/run.hpp"
#include "run/vtu.hpp"
#include "study/study.hpp"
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

/// --max-memory, --force: the memory guard of run and check (docs/reliability.md).
struct MemoryGuard {
  double max_memory_gb = 0.0;  // 0: 80 % of physical memory
  bool force = false;
};

/// Estimates what the case costs before any particle is built, and refuses it (CaseError,
/// exit 2) above the memory limit unless forced.
greenmps::ResourceEstimate guardResources(const greenmps::CaseConfig& config,
                                          const MemoryGuard& guard) {
  greenmps::ResourceEstimate e = greenmps::estimateResources(config);
  if (guard.force) return e;
  if (guard.max_memory_gb > 0.0) {
    greenmps::refuseOverMemory(config, e, guard.max_memory_gb * 1e9, "--max-memory");
  } else if (const double ram = greenmps::physicalMemoryBytes(); ram > 0.0) {
    greenmps::refuseOverMemory(config, e, 0.8 * ram, "80 % of physical memory");
  }
  return e;
}

/// The folder of `run` and `check`: --out, else runs/<case name> (SPEC §7).
std::filesystem::path runFolder(const greenmps::CaseConfig& config, const std::string& out) {
  return out.empty() ? std::filesystem::path("runs") / config.name : std::filesystem::path(out);
}

int runVerb(const std::string& case_path, const std::vector<std::string>& overrides,
            const std::string& out, int threads, const std::string& command_line, bool resume,
            bool overwrite, const MemoryGuard& guard) {
  const greenmps::CaseConfig config = greenmps::loadCase(case_path, overrides);
  guardResources(config, guard);
  greenmps::RunOptions options;
  options.out_dir = runFolder(config, out);
  options.threads = threads;
  options.command_line = command_line;
  options.resume = resume;
  options.overwrite = overwrite;
  std::fprintf(stderr, "greenmps %s: %s %s into %s\n", greenmps::kVersion,
               resume ? "resuming" : "running", case_path.c_str(),
               options.out_dir.string().c_str());
  const greenmps::RunSummary s = greenmps::runCase(config, options);
  std::fprintf(stderr,
               "%s: %ld steps, %.4f s simulated in %.1f s wall, %.3g particle-steps/s (%zu "
               "particles)\n",
               s.status.c_str(), s.steps, s.simulated_time, s.wall_seconds,
               s.particle_steps_per_second, s.particles);
  for (const std::string& w : s.warnings)
    std::fprintf(stderr, "greenmps: warning: %s\n", w.c_str());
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

/// The deck and the protection as the lattice builds them (docs/case-format.md): each face
/// on the nearest lattice line. Said beside the nominal sizes, since the probes at c0, b0 and
/// R0 follow the nominal deck height.
void printBuiltGreenWater(const greenmps::CaseConfig& config, const greenmps::Particles<2>& p) {
  const greenmps::GreenWaterConfig& g = *config.green_water;
  const double l0 = config.particles.spacing;
  const greenmps::GreenWaterAsBuilt built = greenmps::greenWaterAsBuilt(config, p);
  const double deck = built.deck_height;
  if (!std::isfinite(deck)) {
    std::printf("deck: no particle on the structure at this resolution\n");
    return;
  }
  if (std::abs(deck - g.deck_height) > 1e-9 * l0)
    std::printf(
        "deck: built at %.6g m, the lattice line nearest green_water.deck_height = %.6g m "
        "(l0 = %.6g m); the probes c0, b0 and R0 stay at the nominal height\n",
        deck, g.deck_height, l0);
  else
    std::printf("deck: built at %.6g m (green_water.deck_height, on the lattice)\n", deck);
  const greenmps::GreenWaterProtection& q = g.protection;
  if (q.type == "none") return;
  std::printf(
      "protection: built lb = %.6g m, tb = %.6g m (length %.6g m, thickness %.6g m, "
      "each face on the nearest lattice line)\n",
      built.protection_length, built.protection_thickness, q.length, q.thickness);
}

int checkVerb(const std::string& case_path, const std::vector<std::string>& overrides,
              const std::string& out, const MemoryGuard& guard) {
  const greenmps::CaseConfig config = greenmps::loadCase(case_path, overrides);
  const std::filesystem::path dir = runFolder(config, out);
  if (greenmps::holdsRun(dir)) {
    // The default folder of `check` is the one `run` uses: its case.toml is the run's record.
    throw greenmps::CheckpointError(dir.string() +
                                    " holds a run, whose case.toml check would replace: give "
                                    "check another --out (e.g. --out " +
                                    (dir.string() + "-check") + ")");
  }
  const greenmps::ResourceEstimate e = guardResources(config, guard);
  const greenmps::Particles<2> p = greenmps::buildParticles<2>(config);
  greenmps::checkProbesCanMeasure(config, p, greenmps::guardBox(config, p));
  const greenmps::ParticleCounts c = greenmps::countParticles(p);
  const double l0 = config.particles.spacing;
  const auto small = greenmps::fluidLatticeConstants(config, config.method.re_small * l0);
  const auto large = greenmps::fluidLatticeConstants(config, config.method.re_large * l0);
  const long steps = std::lround(config.time.end / config.time.step);
  std::printf("case: %s (%s)\n", config.name.c_str(), case_path.c_str());
  std::printf("particles: total=%zu fluid=%zu wall=%zu dummy=%zu\n", c.total, c.fluid, c.wall,
              c.dummy);
  std::printf("spacing: l0=%.6g m  r_e small=%.3g l0 large=%.3g l0\n", l0, config.method.re_small,
              config.method.re_large);
  const greenmps::RowLattice packing = greenmps::fluidLattice(config);
  if (config.particles.packing == "hexagonal")
    std::printf(
        "packing: hexagonal rows a=%.4f l0 apart, h=%.4f l0, h/a=%.4f (regular: 0.8660; "
        "pnd0 and lambda0 on them)\n",
        packing.a / l0, packing.h / l0, packing.h / packing.a);
  else
    std::printf("packing: square lattice of l0\n");
  std::printf("lattice: pnd0 small=%.4f large=%.4f  lambda0 large=%.4f l0^2\n", small.pnd0,
              large.pnd0, large.lambda0 / (l0 * l0));
  if (config.time.courant_action == "adapt") {
    std::printf("time: dt<=%.4g s (Courant-adapted, C<=%.3g) end=%.4g s steps>=%ld\n",
                config.time.step, config.time.courant_max, config.time.end, steps);
  } else {
    std::printf("time: dt=%.4g s end=%.4g s steps=%ld (fixed dt)\n", config.time.step,
                config.time.end, steps);
  }
  if (config.settleSteps() > 0) {
    const long free = config.settleSteps() - config.settleDampedSteps();
    std::printf(
        "settle: %.4g s before t = 0 (%ld steps of dt, velocities damped, tau = %.4g s%s)\n",
        config.settleTime(), config.settleSteps(), config.settle.damping_time,
        free > 0 ? ("; the last " + std::to_string(free) + " undamped").c_str() : "");
  }
  // The method's departures from the defaults, so that a case's choices beyond the paper's
  // (and its own non-default ones) are seen before a run.
  const std::vector<std::string> changes = greenmps::methodChanges(config.method);
  std::string changed;
  for (const auto& change : changes) changed += (changed.empty() ? "" : ", ") + change;
  std::printf("method: %s\n",
              changes.empty()
                  ? "the defaults (docs/case-format.md)"
                  : ("differs from the defaults (docs/case-format.md): " + changed).c_str());
  // The names, which --set addresses (probe.NAME.KEY=VALUE), the generated ones included.
  auto names = [](const char* what, const auto& elements) {
    std::string list;
    for (const auto& element : elements) list += (list.empty() ? "" : ", ") + element.name;
    std::printf("%s (%zu): %s\n", what, elements.size(), list.c_str());
  };
  names("bodies", config.bodies);
  names("fluids", config.fluids);
  names("probes", config.probes);
  if (config.green_water) printBuiltGreenWater(config, p);
  const double bytes = static_cast<double>(c.total) * greenmps::kBytesPerParticle +
                       e.lattice_nodes * greenmps::kBytesPerLatticeNode;
  const double particle_steps = static_cast<double>(c.total) * e.steps;
  const int threads = greenmps::threadCount();
  std::printf(
      "estimate: memory %.3g MB (%zu particles x %.0f bytes; %.3g estimated before "
      "building)\n",
      bytes * 1e-6, c.total, greenmps::kBytesPerParticle, e.particles);
  std::printf(
      "estimate: run time %.3g s on %d thread(s) (%.3g particle-steps at %.3g "
      "particle-steps/s per thread, conservative)\n",
      particle_steps / (greenmps::kParticleStepsPerThreadSecond * threads), threads, particle_steps,
      greenmps::kParticleStepsPerThreadSecond);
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

/// Refuses a first argument that is neither an option nor a command: prints the error, naming
/// the nearest command when one is within two edits (CLI11 would say "A subcommand is
/// required", as if none had been given), and returns true; false for an option or a command.
bool refusedUnknownCommand(CLI::App& app, const char* first) {
  const std::vector<CLI::App*> commands = app.get_subcommands({});
  if (first[0] != '-' && std::none_of(commands.begin(), commands.end(),
                                      [&](CLI::App* c) { return c->get_name() == first; })) {
    std::string names, suggestion;
    int best = 3;  // suggest a command within edit distance 2
    for (const CLI::App* c : commands) {
      names += (names.empty() ? "" : ", ") + c->get_name();
      const int d = greenmps::toml_reader::editDistance(c->get_name(), first);
      if (d < best) {
        best = d;
        suggestion = " (did you mean \"" + c->get_name() + "\"?)";
      }
    }
    std::fprintf(stderr, "greenmps: unknown command \"%s\"%s; the commands: %s (greenmps --help)\n",
                 first, suggestion.c_str(), names.c_str());
    return true;
  }
  return false;
}

/// The message and exit code of the error a command ended with (called in a catch block,
/// it rethrows the current exception): 2 for an input the user can fix, 3 or 130 for a run
/// recorded as failed or interrupted, 1 otherwise.
int reportError() {
  try {
    throw;
  } catch (const greenmps::CaseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const greenmps::GeometryError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const greenmps::CheckpointError& e) {
    std::fprintf(stderr, "greenmps: %s\n", e.what());
    return 2;
  } catch (const greenmps::RunNotRecorded& e) {  // the exit code of how it ended, as recorded
    std::fprintf(stderr, "greenmps: error: %s\n", e.what());
    return e.status == "failed" ? 3 : e.status == "interrupted" ? 130 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "greenmps: error: %s\n", e.what());
    return 1;
  }
  return 1;
}

/// What the command line sets, for every command.
struct CliValues {
  std::string case_path, out;
  std::vector<std::string> overrides;
  int threads = 0;
  bool resume = false, overwrite = false;
  MemoryGuard guard;
  greenmps::BenchOptions bench;
  std::string study_path, emit_slurm;
  greenmps::StudyOptions study;
  bool no_report = false;
  std::vector<std::string> report_dirs;
  std::vector<std::string> facts_dirs;
  std::string report_out;
};

CLI::App* addRun(CLI::App& app, CliValues& v) {
  CLI::App* run = app.add_subcommand("run", "run a case into a run folder");
  run->add_option("CASE", v.case_path, "case file (TOML)")->required();
  run->add_option("--out", v.out, "run folder (default runs/<case name>)");
  run->add_option("--threads", v.threads, "OpenMP threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  run->add_option("--set", v.overrides, "override a case key: KEY=VALUE (dotted TOML path)");
  run->add_flag("--resume", v.resume, "continue the run folder from its checkpoint/");
  run->add_flag("--overwrite", v.overwrite,
                "replace a run already in the run folder (without it such a folder is refused)")
      ->excludes("--resume");
  run->add_option("--max-memory", v.guard.max_memory_gb,
                  "refuse cases estimated above this many GB (default: 80 % of RAM)")
      ->check(CLI::PositiveNumber);
  run->add_flag("--force", v.guard.force, "run even when the memory estimate is over the limit");
  return run;
}

CLI::App* addCheck(CLI::App& app, CliValues& v) {
  CLI::App* check = app.add_subcommand("check", "validate a case and write its initial state");
  check->add_option("CASE", v.case_path, "case file (TOML)")->required();
  check->add_option("--out", v.out, "folder for the initial state (default runs/<case name>)");
  check->add_option("--set", v.overrides, "override a case key: KEY=VALUE (dotted TOML path)");
  check
      ->add_option("--max-memory", v.guard.max_memory_gb,
                   "refuse cases estimated above this many GB (default: 80 % of RAM)")
      ->check(CLI::PositiveNumber);
  check->add_flag("--force", v.guard.force, "build the particles even over the memory limit");
  return check;
}

CLI::App* addBench(CLI::App& app, CliValues& v) {
  CLI::App* bench = app.add_subcommand("bench", "the performance benchmark (docs/performance.md)");
  bench->add_option("--resolution", v.bench.resolution, "h1/l0 of the C4 case (16..256)")
      ->check(CLI::Range(4, 512));
  bench->add_option("--threads", v.bench.threads, "OpenMP threads")->check(CLI::Range(1, 1024));
  bench->add_option("--steps", v.bench.steps, "time steps from t = 0")
      ->check(CLI::Range(1, 1000000));
  bench->add_option("--case", v.bench.case_file, "a [green_water] case file instead of C4");
  bench->add_option("--json", v.bench.json_path, "where to write the results");
  bench->add_option("--set", v.bench.overrides, "override a case key: KEY=VALUE");
  return bench;
}

CLI::App* addStudy(CLI::App& app, CliValues& v) {
  CLI::App* study = app.add_subcommand(
      "study",
      "run a parameter matrix (skipping complete members, resuming interrupted ones), "
      "then report");
  study->add_option("STUDY", v.study_path, "study file (TOML)")->required();
  study->add_option("--jobs", v.study.jobs, "members run at once (default 1)")
      ->check(CLI::Range(1, 256));
  study
      ->add_option("--threads", v.study.threads,
                   "threads in all, shared by the jobs (default: all cores)")
      ->check(CLI::Range(1, 1024));
  study->add_option("--only", v.study.only, "run only members matching this glob");
  study
      ->add_option("--member-index", v.study.member_index,
                   "run only the I-th selected member (Slurm array task)")
      ->check(CLI::Range(0, 100000));
  study->add_flag("--list", v.study.list, "list the members and their states; run nothing");
  study->add_flag("--no-report", v.no_report, "do not write the report at the end");
  study->add_option("--report-out", v.study.report_out,
                    "report folder (default <study folder>/report)");
  study->add_option("--emit-slurm", v.emit_slurm,
                    "write a Slurm job array for the study into this folder; run nothing");
  return study;
}

CLI::App* addReport(CLI::App& app, CliValues& v) {
  CLI::App* report = app.add_subcommand("report", "derived quantities, tables and plots");
  report->add_option("DIR", v.report_dirs, "run folders or study folders")->required();
  report->add_option("--out", v.report_out,
                     "report folder (default <study folder>/report, or ./report)");
  return report;
}

/// `greenmps facts`: what the report reads from the C++ (docs/study-format.md).
CLI::App* addFacts(CLI::App& app, CliValues& v) {
  CLI::App* facts =
      app.add_subcommand("facts", "the site defaults and decks as built the report reads, as JSON");
  facts->add_option("RUN_DIR", v.facts_dirs, "run folders whose deck as built to print");
  return facts;
}

/// `greenmps study`: the study run, or with --emit-slurm its Slurm job array.
int studyVerb(CliValues& v) {
  const greenmps::Study s = greenmps::loadStudy(v.study_path);
  if (!v.emit_slurm.empty()) {
    const int t = v.study.threads > 0 ? v.study.threads : 2;
    for (const auto& f : greenmps::emitSlurm(s, v.emit_slurm, v.study_path, "", t, v.study.only)) {
      std::printf("wrote %s\n", f.string().c_str());
    }
    return 0;
  }
  v.study.report = !v.no_report;
  return greenmps::runStudy(s, v.study);
}

/// The command line; main() below only adds a last catch, so that nothing escapes it.
int cliMain(int argc, char** argv) {
  CLI::App app{"greenmps: MPS solver for green water on fixed structures", "greenmps"};
  app.set_version_flag("--version",
                       std::string(greenmps::kVersion) + " (" + greenmps::kGitCommit + ")");
  app.require_subcommand(1);
  CliValues v;
  CLI::App* run = addRun(app, v);
  CLI::App* check = addCheck(app, v);
  CLI::App* bench = addBench(app, v);
  CLI::App* study = addStudy(app, v);
  CLI::App* report = addReport(app, v);
  CLI::App* facts = addFacts(app, v);

  // Without a command, the help; a mistyped one is named.
  if (argc == 1) {
    std::cout << app.help();
    return 2;
  }
  if (refusedUnknownCommand(app, argv[1])) return 2;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version end here with 0; a usage error gets the exit code of every other
    // input error, 2, instead of CLI11's own (105 for a value out of range, 108 for flags that
    // exclude each other).
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (run->parsed())
      return runVerb(v.case_path, v.overrides, v.out, v.threads, joinArgs(argc, argv), v.resume,
                     v.overwrite, v.guard);
    if (check->parsed()) return checkVerb(v.case_path, v.overrides, v.out, v.guard);
    if (bench->parsed()) return greenmps::runBench(v.bench);
    if (study->parsed()) return studyVerb(v);
    if (report->parsed()) return greenmps::runReport(v.report_dirs, v.report_out);
    if (facts->parsed()) return greenmps::runFacts(v.facts_dirs);
  } catch (...) {
    return reportError();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return cliMain(argc, argv);
  } catch (const std::exception& e) {  // thrown while the command line is being set up
    std::fprintf(stderr, "greenmps: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "greenmps: error: unknown exception\n");
  }
  return 1;
}
