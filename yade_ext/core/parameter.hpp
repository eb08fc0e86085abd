// Parameter declarations: each physical parameter's name, unit, allowed range, default and doc live
// in one ParameterSpec; validation, the Python binding, --help and the docs all read it.
#pragma once
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace yade_ext {

/// Formats a number for messages like %g (std::to_string prints 0.000006 or 500.000000).
inline std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

/// Thrown for any invalid input. Becomes `yade_ext.ParameterError` (a ValueError) in Python.
class ParameterError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Allowed range of a real parameter: [lo, hi] with each end open or closed.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  bool contains(double v) const {
    if (!std::isfinite(v)) return false;  // NaN and infinity are never valid inputs
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
  }
  std::string describe() const {
    std::ostringstream s;
    s.precision(12);
    if (std::isinf(hi)) {
      s << (lo_open ? "> " : ">= ") << lo;
    } else {
      s << "in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
    }
    return s.str();
  }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range closed(double a, double b) { return {a, b, false, false}; }
  static Range left_open(double a, double b) { return {a, b, true, false}; }
};

struct ParameterSpec {
  const char* name;    ///< snake_case name used in C++, Python and config files
  const char* symbol;  ///< symbol in the docs (k1, φf, ...)
  const char* unit;    ///< SI unit
  double default_value;
  Range range;
  const char* doc;
};

/// Collects every violation so that all of them are reported at once.
class Violations {
 public:
  explicit Violations(std::string owner) : owner_(std::move(owner)) {}
  void check(const ParameterSpec& spec, double value) {
    if (!spec.range.contains(value)) {
      add(std::string(spec.name), value, "must be " + spec.range.describe());
    }
  }
  void add(const std::string& name, double value, const std::string& rule) {
    std::ostringstream s;
    s.precision(12);
    s << owner_ << "." << name << " = " << value << " is invalid: " << rule;
    messages_.push_back(s.str());
  }
  void add_message(const std::string& msg) { messages_.push_back(owner_ + ": " + msg); }
  void throw_if_any() const {
    if (messages_.empty()) return;
    std::string all;
    for (size_t k = 0; k < messages_.size(); ++k) {
      if (k) all += "; ";
      all += messages_[k];
    }
    throw ParameterError(all);
  }

 private:
  std::string owner_;
  std::vector<std::string> messages_;
};

}  // namespace yade_ext
