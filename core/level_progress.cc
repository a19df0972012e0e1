// SPDX-License-Identifier: Apache-2.0
#include "core/level_progress.h"

#include <algorithm>

namespace meshadapt::core {

LevelProgress::LevelProgress(const std::function<void(double)>& report, int levels, double shrink_guess)
    : report_(report ? &report : nullptr), levels_(levels), shrink_(shrink_guess) {}

double LevelProgress::Seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

void LevelProgress::SetupDone() {
  if (report_ == nullptr) return;
  setup_s_ = Seconds();
  Report();
}

void LevelProgress::StartLevel() {
  if (report_ == nullptr) return;
  ++level_;
  in_level_ = true;
  level_start_s_ = Seconds();
  level_fraction_ = 0;
}

void LevelProgress::Step(double level_fraction) {
  if (report_ == nullptr || !in_level_) return;
  level_fraction_ = std::clamp(level_fraction, level_fraction_, 1.0);
  Report();
}

void LevelProgress::LevelDone() {
  if (report_ == nullptr || !in_level_) return;
  in_level_ = false;
  const double level_s = Seconds() - level_start_s_;
  if (level_ > 0 && last_level_s_ > 0) shrink_ = std::clamp(level_s / last_level_s_, 0.05, 2.0);
  last_level_s_ = level_s;
  Report();
}

void LevelProgress::Report() {
  const double now = Seconds();
  // `base`: the whole time of the current level (extrapolated from its steps, else the last level's times
  // the shrink, else, nothing timed yet, a guess of ten set-ups), or of the last finished one.
  double base = 0, left_in_level = 0;
  int next_level = level_ + 1;  // the first level not started
  if (in_level_) {
    const double spent = now - level_start_s_;
    base = level_fraction_ > 0 ? spent / level_fraction_
           : last_level_s_ > 0 ? last_level_s_ * shrink_
                               : 10 * setup_s_;
    base = std::max(base, spent);
    left_in_level = base - spent;
  } else if (level_ >= 0) {
    base = last_level_s_;
  } else {
    base = 10 * setup_s_ / shrink_;  // so that the first level is ten set-ups
  }
  double future = 0;
  for (int j = next_level; j < levels_; ++j) {
    base *= shrink_;
    future += base;
  }
  const double remaining = left_in_level + future + setup_s_;  // the final checks cost about the set-up
  const double share = now + remaining > 0 ? now / (now + remaining) : 0;
  const double next = std::clamp(share, last_, kMax);
  if (next <= last_) return;
  last_ = next;
  (*report_)(next);
}

}  // namespace meshadapt::core
