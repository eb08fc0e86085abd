// ThreadGovernor: the OpenMP team size chosen at run time from the measured step rate.
//
// Why: each step has eight parallel regions (two more at a neighbour-list rebuild), each closed by
// a barrier. When another program
// keeps a core busy, a team as large as the machine waits at every barrier for a thread the
// kernel has descheduled, and a run becomes 10-80x slower than on one thread. A static choice
// cannot be right both on an idle and on a loaded machine, so the engine measures: it runs most
// of the time with its current team size and, now and then, one short "probe" epoch with one
// thread more or less; it switches when the probe is faster by a margin. Probes are rare while
// the choice keeps being confirmed (the interval doubles up to max_probe_interval epochs) and
// come at once when the rate of the current team drops (another program started). A probe that is
// clearly slower is cut short after a few steps.
//
// Results do not depend on the team size (every parallel loop writes per-item slots and reduces
// in a fixed order), so switching never changes a bit of the trajectory.
#pragma once

#include <string>
#include <vector>

namespace yade_ext {

class ThreadGovernor {
 public:
  struct Options {
    double epoch_seconds = 0.25;   ///< wall time of one measurement epoch
    long min_epoch_steps = 8;      ///< and at least this many steps
    int max_probe_interval = 120;  ///< longest wait between probes, in epochs (30 s)
    double switch_margin = 1.05;   ///< switch when the probe's rate exceeds the current's by this factor
    double drop_trigger =
        0.7;  ///< probe at once when the rate falls below this share of the last confirmed one
    /// A probe ends early, as lost, once it has taken this many times the current team's time for
    /// its steps (plus probe_abort_slack): a team that waits for a descheduled thread at every
    /// barrier can be 100x slower, and a full epoch of it would cost more than all else.
    double probe_abort_factor = 2.0;
    double probe_abort_slack = 0.005;  ///< [s]
  };

  ThreadGovernor() = default;
  /// Team sizes 1..max_threads; starts with one thread (the first probe tries two).
  void reset(int max_threads, const Options& options);
  bool active() const { return max_threads_ > 1; }
  int max_threads() const { return max_threads_; }
  /// Team size for the next step.
  int threads() const { return trial_; }
  /// Team size chosen (the one outside probe epochs).
  int chosen() const { return current_; }
  /// Accounts one step of `seconds` wall time with threads(), ending at step `step`.
  void record_step(double seconds, long step);
  /// Decisions since the last call, one line each (switches, and the first choice).
  std::vector<std::string> pop_log();
  long switches() const { return switches_; }
  long probes() const { return probes_; }

  Options options;

 private:
  void end_epoch(double rate, long step);
  void start_probe();
  void note(const std::string& line);

  int max_threads_ = 1;
  int current_ = 1;     // chosen team size
  int trial_ = 1;       // team size of the running epoch (== current_ except in a probe)
  int direction_ = -1;  // next probe: current_ - 1 (-1) or current_ + 1 (+1)
  double epoch_seconds_ = 0;
  long epoch_steps_ = 0;
  double current_rate_ = 0;    // steps/s of the last normal epoch
  double confirmed_rate_ = 0;  // steps/s when the choice was last confirmed
  int probe_interval_ = 1;     // epochs between probes
  int countdown_ = 1;          // normal epochs until the next probe
  bool decided_once_ = false;
  long switches_ = 0, probes_ = 0;
  std::vector<std::string> log_;
  long log_dropped_ = 0;
};

}  // namespace yade_ext
