#include "common/tensorboard/event_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "common/tensorboard/tfrecord.h"
#include "common/text_file.h"

namespace socnav::common::tensorboard {

std::vector<tensorflow::Event> ReadEvents(const std::string& path) {
  const std::vector<std::string> records = ParseRecords(ReadTextFile(path), path);
  std::vector<tensorflow::Event> events(records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (!events[i].ParseFromString(records[i])) {
      throw std::runtime_error(fmt::format("{}: record {}: unparsable Event", path, i));
    }
  }
  return events;
}

std::vector<ScalarEvent> ScalarsOf(const std::vector<tensorflow::Event>& events) {
  std::vector<ScalarEvent> scalars;
  for (const tensorflow::Event& event : events) {
    for (const tensorflow::Summary::Value& v : event.summary().value()) {
      if (v.value_case() == tensorflow::Summary::Value::kSimpleValue) {
        scalars.push_back({v.tag(), event.step(), v.simple_value()});
      }
    }
  }
  return scalars;
}

std::vector<std::string> EventFilesIn(const std::string& dir) {
  std::vector<std::string> files;
  if (!std::filesystem::is_directory(dir)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().filename().string().rfind("events.out.tfevents.", 0) == 0) {
      files.push_back(entry.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace socnav::common::tensorboard
