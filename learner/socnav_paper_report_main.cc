// socnav-paper-report: the paper's Table II and Fig. 6 from the runs bench/paper/run_all.sh
// made under one root (<root>/<method>/seed-<n>/): table2.md (with Fig. 6's final values),
// fig6.csv and fig6.png.
// Exit codes: 0 written, 1 unreadable runs or unwritable output, 2 bad arguments.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "common/process/process_main.h"
#include "learner/paper_report.h"

int main(int argc, char** argv) {
  namespace process = socnav::common::process;
  CLI::App app{"socnav paper report: Table II and Fig. 6 over the harness's runs"};
  std::string root, out;
  app.add_option("--root", root, "folder of <method>/seed-<n>/ runs")->required();
  app.add_option("--out", out, "output folder (default: --root)");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;
  if (out.empty()) out = root;
  return process::RunReportingFailure("socnav-paper-report", [&] {
    for (const std::string& file : socnav::learner::WritePaperReport(root, out)) {
      std::printf("wrote %s\n", file.c_str());
    }
    return process::kExitOk;
  });
}
