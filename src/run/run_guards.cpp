// The guards on every step (non-finite state, PPE failures, speed jumps, the Courant number,
// fluid leaving the domain) and the settling before t = 0, which runs under the same guards.
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "mps/parallel.hpp"
#include "run/diagnose.hpp"
#include "run/run_loop.hpp"

namespace greenmps::run_detail {

namespace {

/// Removes the fluid particles outside [lo, hi]; returns how many (and logs where).
template <int Dim>
std::size_t removeOutside(Particles<Dim>& p, const Vec<Dim>& lo, const Vec<Dim>& hi, double time,
                          std::ostream& log) {
  std::vector<std::size_t> keep;
  keep.reserve(p.size());
  std::size_t removed = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& x = p.position[i];
    const bool out =
        p.kind[i] == Kind::fluid &&
        (!x.allFinite() || (x.array() < lo.array()).any() || (x.array() > hi.array()).any());
    if (out) {
      ++removed;
      log << "# t=" << time << " s: fluid particle id " << p.id[i] << " left the domain at ("
          << x[0] << ", " << x[1] << ") and was removed\n";
    } else {
      keep.push_back(i);
    }
  }
  if (removed == 0) return 0;
  p.forEachField([&](const char*, auto& field) {
    for (std::size_t k = 0; k < keep.size(); ++k) field[k] = field[keep[k]];
    field.resize(keep.size());
  });
  p.owned = p.size();
  return removed;
}

}  // namespace

template <int Dim>
bool RunLoop<Dim>::guard(const StepInfo& info, double previous_speed) {
  const double t = st_.time;
  if (!info.ppe_converged)
    log_ << "# warning: t=" << t << " s step " << st_.steps << ": PPE did not converge in "
         << info.ppe_iterations << " iterations (relative residual " << info.ppe_residual << ")\n";
  if (!info.finite) {
    failNonFinite("at t = " + std::to_string(t) + " s (step " + std::to_string(st_.steps) + ")");
    return false;
  }
  if (tooManyPpeFailures(info,
                         "at t = " + std::to_string(t) + " s, step " + std::to_string(st_.steps)))
    return false;
  // A one-step jump of the largest speed is how a blow-up starts (a pair pressed together,
  // a pressure spike, a particle thrown): say which particle and its surroundings, while
  // the run may still recover or before the guards below stop it.
  if (previous_speed > 0.0 && info.max_speed > kSpeedJump * previous_speed &&
      info.courant > kJumpMinCourant && speed_jump_warnings_++ < 10)
    log_ << "# warning: t=" << t << " s step " << st_.steps << ": the largest speed jumped from "
         << previous_speed << " to " << info.max_speed << " m/s in one step: " << describeFastest()
         << "\n";
  if (info.courant > tc_.courant_max && !adapt_) {
    if (stop_on_courant_) {
      fail("Courant number " + std::to_string(info.courant) + " > " +
           std::to_string(tc_.courant_max) + " at t = " + std::to_string(t) +
           " s: " + describeFastest());
      return false;
    }
    if (st_.courant_warnings++ < 10)
      log_ << "# warning: t=" << t << " s: Courant number " << info.courant << " > "
           << tc_.courant_max << " (max speed " << info.max_speed << " m/s): " << describeFastest()
           << "\n";
  }
  return removeLeavers(t);
}

template <int Dim>
void RunLoop<Dim>::failNonFinite(const std::string& at) {
  fail("non-finite position, velocity or pressure " + at + ": " +
       describeNonFinite<Dim>(p_, start_position_));
}

template <int Dim>
bool RunLoop<Dim>::tooManyPpeFailures(const StepInfo& info, const std::string& last) {
  st_.ppe_failures = info.ppe_converged ? 0 : st_.ppe_failures + 1;
  if (info.ppe_converged || config_.method.ppe_max_failures <= 0 ||
      st_.ppe_failures < config_.method.ppe_max_failures)
    return false;
  fail("the PPE did not converge for " + std::to_string(st_.ppe_failures) +
       " consecutive steps (method.ppe_max_failures), last " + last + ", relative residual " +
       format("%.3g", info.ppe_residual));
  return true;
}

template <int Dim>
void RunLoop<Dim>::keepStartPositions() {
  start_position_.resize(static_cast<std::size_t>(st_.initial_total));  // by id: the step
  for (std::size_t i = 0; i < p_.size(); ++i)                           // may reorder
    start_position_[static_cast<std::size_t>(p_.id[i])] = p_.position[i];
}

template <int Dim>
bool RunLoop<Dim>::removeLeavers(double t) {
  const std::size_t removed = removeOutside(p_, lo_, hi_, t, log_);
  if (removed == 0) return true;
  // Indices moved: the solver's wall mirrors and lists must be rebuilt, exactly as a resumed
  // run rebuilds them from the compacted arrays.
  reinitialize(solver_->time(), p_.position);
  st_.removed_total += static_cast<std::int64_t>(removed);
  if (static_cast<double>(st_.removed_total) >
      config_.domain.max_outside_fraction * static_cast<double>(st_.initial_fluid)) {
    fail(std::to_string(st_.removed_total) +
         " fluid particles left the domain by t = " + std::to_string(t) +
         " s, more than domain.max_outside_fraction (ids and positions in log.txt)");
    return false;
  }
  return true;
}

// Nothing is sampled or checkpointed while settling: every file's time axis starts at the
// settled state, and a checkpoint must hold a time on that axis. A signal here stops the run
// with no state to resume (a study then runs the member again).
template <int Dim>
bool RunLoop<Dim>::settle() {
  const long steps = config_.settleSteps();
  if (steps == 0) return true;
  const double dt = tc_.step;
  const double damping = std::exp(-dt / config_.settle.damping_time);
  const long damped = config_.settleDampedSteps();  // settle.free_time: the rest run free
  const double wall_start = omp_get_wtime();
  long unconverged = 0;
  settling_ = true;
  double last_settle_note = wall_start;
  for (long k = 1; k <= steps; ++k) {
    const double t = -static_cast<double>(steps - k) * dt;  // at the end of this step
    if (g_signal.load() != 0) {
      summary_.status = "interrupted";
      summary_.reason = "signal " + std::to_string(g_signal.load()) +
                        " while settling, at t = " + format("%.4g", t - dt) +
                        " s: the run had not started and left no checkpoint; run it again "
                        "(--overwrite)";
      return false;
    }
    keepStartPositions();
    const StepInfo info = solver_->step(p_, dt);
    settled_steps_ = k;
    if (k <= damped)
      parallelFor(p_.size(), [&](std::size_t i) {
        if (p_.kind[i] == Kind::fluid) p_.velocity[i] *= damping;
      });
    if (!info.finite) {
      failNonFinite("while settling, at t = " + format("%.4g", t) + " s");
      return false;
    }
    if (!info.ppe_converged) ++unconverged;
    if (tooManyPpeFailures(info, "at t = " + format("%.4g", t) + " s while settling") ||
        !removeLeavers(t))
      return false;
    const double now = omp_get_wtime();
    // log.txt has no step line before t = 0: a note every 10 s of wall time says how far the
    // settling is (a study's progress reads it, loggedTime), and the last is flushed.
    if (now - last_settle_note > 10.0) {
      last_settle_note = now;
      log_ << "# settling: t = " << t << " s, step " << k << " of " << steps << "\n";
      flushLog();
    }
    if (options_.progress && now - last_progress_ > (tty_ ? 0.5 : 10.0)) {
      last_progress_ = now;
      const double eta =
          static_cast<double>(steps - k) / static_cast<double>(k) * (now - wall_start);
      std::fprintf(stderr, "%ssettling: t = %.4f s (to 0)  ETA %s%s", tty_ ? "\r" : "", t,
                   formatDuration(eta).c_str(), tty_ ? "   " : "\n");
      std::fflush(stderr);
    }
  }
  solver_->setTime(0.0);
  settling_ = false;
  steps_wall0_ = omp_get_wtime();
  const std::size_t fastest = fastestFluid<Dim>(p_);
  const double speed = fastest < p_.size() ? p_.velocity[fastest].norm() : 0.0;
  // The run's first step follows the settled motion: "adapt" sizes it, and the speed-jump
  // guard compares it, with the speed left at t = 0 (as after any step of the run).
  st_.last_speed = speed;
  log_ << "# settled for " << config_.settleTime() << " s before t = 0 (" << steps
       << " steps, fluid velocities damped by exp(-dt/" << config_.settle.damping_time << " s) each"
       << (damped < steps ? " of the first " + std::to_string(damped) + " steps, the rest free"
                          : "")
       << ") in " << omp_get_wtime() - wall_start << " s wall: largest fluid speed at t = 0 "
       << speed << " m/s";
  if (unconverged > 0) log_ << "; the PPE did not converge in " << unconverged << " of the steps";
  log_ << "\n";
  flushLog();
  return true;
}

// The members defined here, for RunLoop<2> (run.cpp instantiates the rest).
template bool RunLoop<2>::guard(const StepInfo&, double);
template void RunLoop<2>::failNonFinite(const std::string&);
template bool RunLoop<2>::tooManyPpeFailures(const StepInfo&, const std::string&);
template void RunLoop<2>::keepStartPositions();
template bool RunLoop<2>::removeLeavers(double);
template bool RunLoop<2>::settle();

}  // namespace greenmps::run_detail
