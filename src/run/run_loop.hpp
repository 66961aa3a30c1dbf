// Internal to the run (not an interface of the library): RunLoop, which src/run/run.cpp (opening,
// schedule, outputs, closing) and src/run/run_guards.cpp (settling, the guards on every step)
// share.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mps/solver.hpp"
#include "run/checkpoint.hpp"
#include "run/folder_lock.hpp"
#include "run/probes.hpp"
#include "run/provenance.hpp"
#include "run/run.hpp"
#include "run/series.hpp"
#include "run/vtu.hpp"

namespace greenmps::run_detail {

namespace fs = std::filesystem;

/// The signal (SIGINT or SIGTERM) the run was sent; 0 while none.
extern std::atomic<int> g_signal;

/// "hh:mm:ss", or "--:--:--" for a negative or non-finite duration.
std::string formatDuration(double seconds);
/// snprintf of one or two numbers into a short string.
std::string format(const char* fmt, double a, double b = 0.0);

/// One run of a case into its folder: opening (fresh or resumed), the step loop with its
/// schedule and guards, and the closing record. runCase() is construct + run(). Templated on
/// the dimension as the solver is; instantiated for 2, the dimension of the case format.
template <int Dim>
class RunLoop {
 public:
  RunLoop(const CaseConfig& config, const RunOptions& options);
  RunSummary run();

 private:
  FolderLock lock_;  // first: DIR/.greenmps.lock is held before anything in DIR is read
  void openFolder();
  void buildOrRestore();
  void writeHeader();
  void openSeries();
  void reinitialize(double solver_time, const std::vector<Vec<Dim>>& list_origin,
                    const CoarseOperatorState* coarse = nullptr);
  void sample(double t);
  void snapshot(double t);
  void checkpoint(const char* why);
  /// [settle]: the steps before t = 0, fluid velocities damped, then the clock set to 0;
  /// false when the run must stop (summary_ says why).
  bool settle();
  /// One step with its guards; false when the run must stop (summary_ says why).
  bool advance();
  /// Fails the run on a non-finite state `at` ("at t = … s (step N)"), naming the particle.
  void failNonFinite(const std::string& at);
  /// Counts a step's PPE failure; true (the run failed) at method.ppe_max_failures in a row,
  /// the last `last` ("at t = … s, step N").
  bool tooManyPpeFailures(const StepInfo& info, const std::string& last);
  /// The positions at the start of a step, by particle id, for a non-finite state's diagnosis.
  void keepStartPositions();
  /// Removes the fluid particles outside the domain at t; false (the run failed) once more
  /// than domain.max_outside_fraction of the fluid has gone.
  bool removeLeavers(double t);
  /// The guards on the step just taken; false (and summary_ set) when the run must stop.
  bool guard(const StepInfo& info, double previous_speed);
  void keepSchedule(double dt);
  void progress(double now);
  void finish(double wall);
  /// Warns (log.txt, the summary) of each probe whose series reads 0 in every row.
  void warnSilentProbes();
  std::string describeFastest() const;
  /// Flushes log.txt. A write that failed (a full disk) is said once on stderr and the
  /// stream made writable again, so that the log goes on, with a line saying so, once it
  /// can be written: an ofstream would otherwise stay silent for the rest of the run.
  void flushLog();
  void fail(std::string reason) {
    summary_.status = "failed";
    summary_.reason = std::move(reason);
    // A fixed step that outran the Courant limit before the failure is the likeliest cause
    // (docs/study/history.md: C4 at h1/l0 = 64 with the paper's step): name it and the cure.
    if (tc_.courant_action == "warn" && st_.courant_warnings > 0)
      summary_.reason += "; before it, the Courant number exceeded time.courant_max = " +
                         format("%g", tc_.courant_max) + " in " +
                         std::to_string(st_.courant_warnings) +
                         " step(s) (warnings in log.txt): --set time.courant_action=adapt "
                         "shortens the step only where it would";
  }

  // Speed-jump diagnosis: a factor over the previous step's largest speed, ignored while the
  // flow is slow (Courant number below the threshold: nothing can blow up there yet).
  static constexpr double kSpeedJump = 2.0;
  static constexpr double kJumpMinCourant = 0.05;

  const CaseConfig& config_;
  const RunOptions& options_;
  const TimeConfig& tc_;
  const fs::path dir_;
  const double l0_;
  const bool adapt_;            // time.courant_action = "adapt"
  const bool stop_on_courant_;  // time.courant_action = "stop"
  std::optional<Checkpoint<Dim>> resumed_;
  std::ofstream log_;
  RunState st_;
  Particles<Dim> p_;
  std::optional<MpsSolver<Dim>> solver_;
  Provenance prov_;
  std::vector<std::unique_ptr<Probe<Dim>>> probes_;
  std::vector<SeriesWriter> series_;
  std::optional<PvdIndex> pvd_;
  RunSummary summary_;
  std::vector<Vec<Dim>> start_position_;
  Vec<Dim> lo_, hi_;
  double wall0_ = 0.0, last_progress_ = 0.0, last_checkpoint_wall_ = 0.0;
  double steps_wall0_ = 0.0;  // wall time the steps from t = 0 (or the resume) began
  long settled_steps_ = 0;    // steps of settling this call took
  double t_begin_ = 0.0;
  double checkpoint_time_ = -1.0;  // simulated time of the newest checkpoint; < 0: none yet
  double log_gap_from_ = -1.0;     // when log.txt's writes began to fail; < 0: they do not
  std::int64_t steps_begin_ = 0;
  int speed_jump_warnings_ = 0;
  bool tty_ = false;
  bool settling_ = false;    // in settle(), and after a stop there: no time on the run's axis
  std::string resume_note_;  // why the resume fell back to previous.bin, for log.txt
};

}  // namespace greenmps::run_detail
