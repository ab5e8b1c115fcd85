#pragma once
// socnav-monitor's files (DDS-free): monitor.csv with one row per reported value and
// episodes.csv with one row per episode result (headers are written when a file is new), and
// `liveness`, the age of every process's stats, replaced whole at each refresh.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "monitor/monitor_state.h"

namespace socnav::monitor {

inline constexpr char kStatsCsvHeader[] = "time_s,process,role,name,value\n";
inline constexpr char kEpisodesCsvHeader[] =
    "time_s,actor,world,agent,episode,scenario,success,collision,timeout,episode_time_s,"
    "ego_score,social_score,path_length_m,min_separation_m,jerk,episode_return,"
    "policy_version\n";

// `field` as one CSV field: quoted (quotes doubled) when it holds a comma, quote or newline.
std::string CsvField(const std::string& field);

// monitor.csv rows for every value of `stats`, each ending in '\n'; the time is the sender's.
std::string StatsCsvRows(const ProcessStats& stats);

// The episodes.csv row of `episode` received at wall clock `time_ns`, ending in '\n'.
std::string EpisodeCsvRow(const EpisodeRecord& episode, int64_t time_ns);

class CsvSink {
 public:
  // Appends to `dir`/monitor.csv and `dir`/episodes.csv (the folder is created); throws
  // std::runtime_error naming a file it cannot open.
  explicit CsvSink(const std::string& dir);

  // Appends the rows of `stats` to monitor.csv.
  void Write(const ProcessStats& stats);
  // Appends one row to episodes.csv.
  void Write(const EpisodeRecord& episode, int64_t time_ns);
  // Pushes both files' buffered rows to the OS.
  void Flush();
  // Replaces `dir`/liveness with `text` (through a temporary file and a rename, so a reader never
  // sees half of it); false when it cannot be written.
  bool ReplaceLiveness(const std::string& text) const;

 private:
  std::filesystem::path dir_;
  std::ofstream stats_;
  std::ofstream episodes_;
};

}  // namespace socnav::monitor
