#include "granite/app/progress_line.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace granite::app {

std::optional<double> seconds_left(double elapsed, double from, double to) {
  if (!(to > from) || !(elapsed > 0.0)) return std::nullopt;
  return elapsed * (1.0 - to) / (to - from);
}

ProgressLine::ProgressLine() : terminal_(isatty(fileno(stderr)) != 0) {}

void ProgressLine::report(const std::string& task, double fraction, std::int64_t step, std::size_t particles) {
  const auto now = std::chrono::steady_clock::now();
  if (task != task_) task_ = task, first_ = last_line_ = now, first_fraction_ = fraction, first_step_ = step, next_tenth_ = 0.1;
  const double elapsed = std::chrono::duration<double>(now - first_).count();
  const double rate = elapsed > 0 ? static_cast<double>(step - first_step_) * static_cast<double>(particles) / elapsed : 0.0;
  const std::string speed = particles > 0 ? fmt::format("{:.3g} particle-steps/s", rate) : std::string();
  const std::optional<double> seconds = seconds_left(elapsed, first_fraction_, fraction);
  const std::string left = seconds ? fmt::format("{:.0f} s left", *seconds) : std::string("time left unknown");
  if (terminal_) {
    fmt::print(stderr, "\r[{}] {:5.1f}%  step {}  {}{}{}   ", task, 100.0 * fraction, step, speed, speed.empty() ? "" : "  ",
               left);
    pending_ = true;
    return;
  }
  if (fraction + 1e-9 < next_tenth_ && now - last_line_ < std::chrono::minutes(1)) return;
  next_tenth_ = std::floor(fraction * 10.0 + 1e-9) / 10.0 + 0.1;
  last_line_ = now;
  fmt::print(stderr, "granite: [{}] {:.0f}%, step {}, {}{}{}\n", task, 100.0 * fraction, step, speed, speed.empty() ? "" : ", ",
             left);
}

void ProgressLine::end_line() {
  if (pending_) fmt::print(stderr, "\n");
  pending_ = false;
}

}  // namespace granite::app
