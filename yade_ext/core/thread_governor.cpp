#include "yade_ext/core/thread_governor.hpp"

#include <algorithm>
#include <cstdio>

namespace yade_ext {

namespace {
constexpr std::size_t kMaxLogLines = 200;

std::string rate_text(int threads, double rate) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%d thread%s %.0f steps/s", threads, threads == 1 ? "" : "s", rate);
  return buf;
}
}  // namespace

void ThreadGovernor::reset(int max_threads, const Options& opts) {
  options = opts;
  max_threads_ = std::max(1, max_threads);
  // Start on one thread and probe upward: a first epoch with a team that waits at every barrier
  // for a descheduled thread could last seconds; one thread is never far from the best.
  current_ = trial_ = 1;
  direction_ = +1;
  epoch_seconds_ = 0;
  epoch_steps_ = 0;
  current_rate_ = confirmed_rate_ = 0;
  probe_interval_ = countdown_ = 1;
  decided_once_ = false;
  switches_ = probes_ = 0;
  log_.clear();
  log_dropped_ = 0;
}

void ThreadGovernor::record_step(double seconds, long step) {
  if (!active()) return;
  epoch_seconds_ += seconds;
  ++epoch_steps_;
  const bool lost_probe =
      trial_ != current_ && current_rate_ > 0 &&
      epoch_seconds_ > options.probe_abort_factor * epoch_steps_ / current_rate_ + options.probe_abort_slack;
  if (!lost_probe && (epoch_seconds_ < options.epoch_seconds || epoch_steps_ < options.min_epoch_steps))
    return;
  const double rate = epoch_steps_ / std::max(epoch_seconds_, 1e-12);
  epoch_seconds_ = 0;
  epoch_steps_ = 0;
  end_epoch(rate, step);
}

void ThreadGovernor::start_probe() {
  int t = current_ + direction_;
  if (t < 1 || t > max_threads_) {
    direction_ = -direction_;
    t = current_ + direction_;
  }
  trial_ = t;
  ++probes_;
}

void ThreadGovernor::end_epoch(double rate, long step) {
  if (trial_ == current_) {  // a normal epoch
    current_rate_ = rate;
    if (confirmed_rate_ > 0 && rate < options.drop_trigger * confirmed_rate_) countdown_ = 0;
    if (--countdown_ <= 0) start_probe();
    return;
  }
  // A probe epoch ends: compare with the normal epoch just before it.
  const int probed = trial_;
  char line[256];
  if (rate > options.switch_margin * current_rate_) {
    std::snprintf(line, sizeof line, "step %ld: %d -> %d: %s against %s%s", step, current_, probed,
                  rate_text(probed, rate).c_str(), rate_text(current_, current_rate_).c_str(),
                  probed < current_
                      ? " (fewer threads are faster: a small scene, or another program on a core)"
                      : " (more threads are faster: a core is free)");
    note(line);
    // Keep the direction: a further step the same way is tried next (hill climb). Where there is
    // none (the end of the range), the next probe would only re-test the team just left: later.
    current_ = probed;
    confirmed_rate_ = rate;
    const int further = current_ + direction_;
    probe_interval_ = further >= 1 && further <= max_threads_ ? 1 : 4;
    ++switches_;
  } else {
    if (!decided_once_) {
      std::snprintf(line, sizeof line, "step %ld: keeps %d: %s against %s", step, current_,
                    rate_text(current_, current_rate_).c_str(), rate_text(probed, rate).c_str());
      note(line);
    }
    direction_ = -direction_;
    confirmed_rate_ = current_rate_;
    probe_interval_ = std::min(2 * probe_interval_, std::max(1, options.max_probe_interval));
  }
  decided_once_ = true;
  trial_ = current_;
  countdown_ = probe_interval_;
}

void ThreadGovernor::note(const std::string& line) {
  if (log_.size() < kMaxLogLines) {
    log_.push_back(line);
  } else {
    ++log_dropped_;
  }
}

std::vector<std::string> ThreadGovernor::pop_log() {
  std::vector<std::string> out;
  out.swap(log_);
  if (log_dropped_ > 0) {
    out.push_back(std::to_string(log_dropped_) + " more decision(s) not listed");
    log_dropped_ = 0;
  }
  return out;
}

}  // namespace yade_ext
