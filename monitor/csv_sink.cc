#include "monitor/csv_sink.h"

#include <fmt/format.h>

#include <filesystem>
#include <stdexcept>

namespace socnav::monitor {
namespace {

std::string Seconds(int64_t ns) { return fmt::format("{:.3f}", static_cast<double>(ns) * 1e-9); }

// Opens `path` for appending, writing `header` first when the file is new or empty.
void OpenCsv(const std::filesystem::path& path, const char* header, std::ofstream* out) {
  std::error_code ec;
  const bool fresh =
      !std::filesystem::exists(path, ec) || std::filesystem::file_size(path, ec) == 0;
  out->open(path, std::ios::app);
  if (!*out) throw std::runtime_error("cannot open " + path.string() + " for appending");
  if (fresh) *out << header;
}

}  // namespace

std::string CsvField(const std::string& field) {
  if (field.find_first_of(",\"\n\r") == std::string::npos) return field;
  std::string out = "\"";
  for (const char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string StatsCsvRows(const ProcessStats& stats) {
  std::string out;
  const std::string prefix = fmt::format("{},{},{},", Seconds(stats.timestamp_ns),
                                         CsvField(stats.process), CsvField(stats.role));
  for (const auto& [name, value] : stats.values) {
    out += fmt::format("{}{},{}\n", prefix, CsvField(name), value);
  }
  return out;
}

std::string EpisodeCsvRow(const EpisodeRecord& e, int64_t time_ns) {
  return fmt::format("{},{},{},{},{},{},{:d},{:d},{:d},{},{},{},{},{},{},{},{}\n", Seconds(time_ns),
                     e.actor, e.world, e.agent, e.episode, CsvField(e.scenario), e.success,
                     e.collision, e.timeout, e.time_s, e.ego_score, e.social_score, e.path_length_m,
                     e.min_separation_m, e.jerk, e.episode_return, e.policy_version);
}

CsvSink::CsvSink(const std::string& dir) : dir_(dir) {
  std::filesystem::create_directories(dir);
  OpenCsv(std::filesystem::path(dir) / "monitor.csv", kStatsCsvHeader, &stats_);
  OpenCsv(std::filesystem::path(dir) / "episodes.csv", kEpisodesCsvHeader, &episodes_);
}

void CsvSink::Write(const ProcessStats& stats) { stats_ << StatsCsvRows(stats); }

void CsvSink::Write(const EpisodeRecord& episode, int64_t time_ns) {
  episodes_ << EpisodeCsvRow(episode, time_ns);
}

void CsvSink::Flush() {
  stats_.flush();
  episodes_.flush();
}

bool CsvSink::ReplaceLiveness(const std::string& text) const {
  const std::filesystem::path path = dir_ / "liveness";
  const std::filesystem::path temp = dir_ / "liveness.tmp";
  {
    std::ofstream out(temp, std::ios::trunc);
    out << text;
    out.close();
    if (!out) return false;
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  return !ec;
}

}  // namespace socnav::monitor
