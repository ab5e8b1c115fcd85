#pragma once
// A small operator profiler over LibTorch's RecordFunction callbacks (Debian's LibTorch has no
// Kineto): per operator name its calls and self time (its own time minus the operators it called),
// and the time spent inside top-level operators, so that time outside LibTorch is the rest.

#include <cstdint>
#include <string>
#include <vector>

namespace socnav::bench {

// What one operator name cost while a profile ran.
struct OpCost {
  std::string name;
  uint64_t calls = 0;
  double self_s = 0.0;  // its time minus that of the operators it called
};

struct OpProfileReport {
  std::vector<OpCost> ops;       // most self time first
  uint64_t calls = 0;            // every operator call, nested ones included
  uint64_t top_level_calls = 0;  // calls made from outside any operator
  double in_operators_s = 0.0;   // wall time inside top-level operators, all threads
};

// Records every operator (and autograd function) of every thread between Start and Stop. One
// profile at a time in a process.
class OpProfile {
 public:
  // Starts recording; throws std::logic_error when a profile is already recording.
  void Start();
  // Stops recording and returns what was recorded since Start.
  OpProfileReport Stop();
};

// Markdown table of `report` divided over `units` (e.g. updates): operator, calls per unit, self
// ms per unit, share of `wall_s`; the `max_rows` costliest operators, the rest summed in one row.
std::string OpProfileTable(const OpProfileReport& report, double units, double wall_s,
                           std::size_t max_rows);

}  // namespace socnav::bench
