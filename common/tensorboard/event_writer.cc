#include "common/tensorboard/event_writer.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <climits>
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "common/tensorboard/tfrecord.h"
#include "common/text_file.h"
#include "idl/tensorboard.pb.h"

namespace socnav::common::tensorboard {
namespace {

constexpr char kFileVersion[] = "brain.Event:2";
constexpr int kRgbColorspace = 3;

std::string HostName() {
  char name[HOST_NAME_MAX + 1] = {};
  if (gethostname(name, sizeof(name) - 1) != 0) return "localhost";
  return name;
}

}  // namespace

EventWriter::EventWriter(const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    throw std::runtime_error(
        fmt::format("{}: cannot create the event folder: {}", dir, error.message()));
  }
  path_ = (std::filesystem::path(dir) /
           fmt::format("events.out.tfevents.{}.{}", std::time(nullptr), HostName()))
              .string();
  tensorflow::Event event;
  event.set_file_version(kFileVersion);
  Append(&event);
}

void EventWriter::WriteScalar(const std::string& tag, double value, int64_t step) {
  tensorflow::Event event;
  event.set_step(step);
  tensorflow::Summary::Value* v = event.mutable_summary()->add_value();
  v->set_tag(tag);
  v->set_simple_value(static_cast<float>(value));
  Append(&event);
}

void EventWriter::WriteImage(const std::string& tag, std::string_view png, int height, int width,
                             int64_t step) {
  tensorflow::Event event;
  event.set_step(step);
  tensorflow::Summary::Value* v = event.mutable_summary()->add_value();
  v->set_tag(tag);
  tensorflow::Summary::Image* image = v->mutable_image();
  image->set_height(height);
  image->set_width(width);
  image->set_colorspace(kRgbColorspace);
  image->set_encoded_image_string(png.data(), png.size());
  Append(&event);
}

void EventWriter::Append(tensorflow::Event* event) {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  event->set_wall_time(std::chrono::duration<double>(now).count());
  WriteTextFile(path_, FrameRecord(event->SerializeAsString()), /*append=*/true);
}

}  // namespace socnav::common::tensorboard
