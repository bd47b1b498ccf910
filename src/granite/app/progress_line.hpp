#pragma once
// Progress on stderr, of the stages and of a random packing alike. On a terminal, one line
// rewritten in place. Elsewhere (a batch job's log) a line of its own each time a task passes
// another tenth of its way, or a minute after the last line: the log shows where the run is
// without filling up. The time left is the rest of the task at the rate its fraction has risen
// since the task's first report (in this process); the particle-steps per second are counted
// from there too.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace granite::app {

// The seconds left of a task that has gone from fraction `from` to `to` (of 1) in `elapsed`
// seconds, at that rate; none while it has not moved.
std::optional<double> seconds_left(double elapsed, double from, double to);

class ProgressLine {
 public:
  ProgressLine();  // a terminal or not: stderr's
  explicit ProgressLine(bool terminal) : terminal_(terminal) {}
  ~ProgressLine() { end_line(); }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // `fraction` of the task done at `step`; `particles` 0 leaves out the particle-steps per second.
  void report(const std::string& task, double fraction, std::int64_t step, std::size_t particles);
  // Ends the line a terminal shows, before other output.
  void end_line();

 private:
  bool terminal_, pending_ = false;
  std::string task_;  // the task of the last report, and from when and where its rate counts
  std::chrono::steady_clock::time_point first_, last_line_;
  double first_fraction_ = 0.0, next_tenth_ = 0.1;
  std::int64_t first_step_ = 0;
};

}  // namespace granite::app
