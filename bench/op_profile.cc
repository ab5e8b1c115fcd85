#include "bench/op_profile.h"

#include <ATen/record_function.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>

namespace socnav::bench {
namespace {

using Clock = std::chrono::steady_clock;

struct Frame {
  Clock::time_point start;
  double children_s = 0.0;
};

struct Totals {
  std::mutex mu;
  std::map<std::string, OpCost> ops;
  uint64_t calls = 0;
  uint64_t top_level_calls = 0;
  double in_operators_s = 0.0;
};

Totals& GlobalTotals() {
  static Totals totals;
  return totals;
}

thread_local std::vector<Frame> stack;

std::unique_ptr<at::ObserverContext> OnStart(const at::RecordFunction&) {
  stack.push_back({Clock::now(), 0.0});
  return nullptr;
}

void OnEnd(const at::RecordFunction& fn, at::ObserverContext*) {
  if (stack.empty()) return;  // started before the profile
  const Frame frame = stack.back();
  stack.pop_back();
  const double total = std::chrono::duration<double>(Clock::now() - frame.start).count();
  if (!stack.empty()) stack.back().children_s += total;
  Totals& t = GlobalTotals();
  std::lock_guard<std::mutex> lock(t.mu);
  OpCost& cost = t.ops[fn.name()];
  if (cost.name.empty()) cost.name = fn.name();
  ++cost.calls;
  cost.self_s += total - frame.children_s;
  ++t.calls;
  if (stack.empty()) {
    ++t.top_level_calls;
    t.in_operators_s += total;
  }
}

std::optional<at::CallbackHandle>& Handle() {
  static std::optional<at::CallbackHandle> handle;
  return handle;
}

}  // namespace

void OpProfile::Start() {
  if (Handle()) throw std::logic_error("OpProfile: a profile is already recording");
  Totals& t = GlobalTotals();
  {
    std::lock_guard<std::mutex> lock(t.mu);
    t.ops.clear();
    t.calls = t.top_level_calls = 0;
    t.in_operators_s = 0.0;
  }
  Handle() = at::addGlobalCallback(
      at::RecordFunctionCallback(&OnStart, &OnEnd)
          .scopes({at::RecordScope::FUNCTION, at::RecordScope::BACKWARD_FUNCTION}));
}

OpProfileReport OpProfile::Stop() {
  if (Handle()) at::removeCallback(*Handle());
  Handle().reset();
  Totals& t = GlobalTotals();
  std::lock_guard<std::mutex> lock(t.mu);
  OpProfileReport report;
  for (const auto& [name, cost] : t.ops) report.ops.push_back(cost);
  std::sort(report.ops.begin(), report.ops.end(),
            [](const OpCost& a, const OpCost& b) { return a.self_s > b.self_s; });
  report.calls = t.calls;
  report.top_level_calls = t.top_level_calls;
  report.in_operators_s = t.in_operators_s;
  return report;
}

std::string OpProfileTable(const OpProfileReport& report, double units, double wall_s,
                           std::size_t max_rows) {
  std::string out =
      "| operator | calls per update | self ms per update | share of wall |\n"
      "|---|---:|---:|---:|\n";
  auto row = [&](const std::string& name, double calls, double self_s) {
    out += fmt::format("| {} | {:.1f} | {:.3f} | {:.1f} % |\n", name, calls / units,
                       1e3 * self_s / units, 100.0 * self_s / wall_s);
  };
  uint64_t rest_calls = 0;
  double rest_s = 0.0;
  for (std::size_t i = 0; i < report.ops.size(); ++i) {
    const OpCost& op = report.ops[i];
    if (i < max_rows) {
      row("`" + op.name + "`", static_cast<double>(op.calls), op.self_s);
    } else {
      rest_calls += op.calls;
      rest_s += op.self_s;
    }
  }
  if (rest_calls > 0)
    row(fmt::format("{} other operators", report.ops.size() - max_rows),
        static_cast<double>(rest_calls), rest_s);
  row("outside LibTorch's operators", 0.0, wall_s - report.in_operators_s);
  return out;
}

}  // namespace socnav::bench
