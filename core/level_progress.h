// SPDX-License-Identifier: Apache-2.0
// Progress of a coarsening run by work done, not by passes started: the share reported is the time spent
// over the time spent plus the time still to come, that estimate made from what was measured: the step
// just done within a level (dual families, local simplification) extrapolates the level; the last finished
// level times the measured ratio of one level's time to the one before (a guess until two levels have run)
// estimates the levels after it; the set-up's time stands in for the checks after the last level. An
// estimate that grows holds the share where it was (it never goes back), so the bar can stall, not lie.
#ifndef MESHADAPT_CORE_LEVEL_PROGRESS_H_
#define MESHADAPT_CORE_LEVEL_PROGRESS_H_

#include <chrono>
#include <functional>

namespace meshadapt::core {

class LevelProgress {
 public:
  // `report` (may be empty: then every call is a no-op) receives shares in (0, kMax], never decreasing and
  // never 1: only the caller knows when the run has ended. `shrink_guess`: a level's time over the one
  // before, until two levels have been timed.
  LevelProgress(const std::function<void(double)>& report, int levels, double shrink_guess = 0.5);

  static constexpr double kMax = 0.99;

  void SetupDone();                     // region selected and shaped
  void StartLevel();                    // before a level's first step
  void Step(double level_fraction);     // the share of the current level done, in (0, 1]
  void LevelDone();

 private:
  using Clock = std::chrono::steady_clock;
  double Seconds() const;
  void Report();

  const std::function<void(double)>* report_;
  const int levels_;
  double shrink_;
  const Clock::time_point start_ = Clock::now();
  double setup_s_ = 0;
  int level_ = -1;  // the current (or last finished) level
  bool in_level_ = false;
  double level_start_s_ = 0, level_fraction_ = 0, last_level_s_ = 0;
  double last_ = 0;
};

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_LEVEL_PROGRESS_H_
