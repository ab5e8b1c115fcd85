#pragma once
// TensorBoard event files written by our processes (`tensorboard --logdir runs/` reads them):
// <dir>/events.out.tfevents.<unix seconds>.<hostname>, TensorBoard's own naming, holding TFRecord
// framed tensorflow.Event messages (idl/tensorboard.proto): the file version first, then one
// scalar or image summary per record. Each record reaches the file before its call returns, so a
// live TensorBoard sees it. Not thread-safe: one writer per thread, or a lock around it.

#include <cstdint>
#include <string>
#include <string_view>

namespace tensorflow {
class Event;
}

namespace socnav::common::tensorboard {

class EventWriter {
 public:
  // Creates `dir` (and its parents) if missing and starts the event file there with its
  // "brain.Event:2" version record; a file of the same name (a restart within the same second)
  // is appended to. Throws std::runtime_error naming the folder or file that cannot be written.
  explicit EventWriter(const std::string& dir);

  // Appends scalar `value` under `tag` at `step`. Throws std::runtime_error naming the file.
  void WriteScalar(const std::string& tag, double value, int64_t step);

  // Appends the RGB PNG `png` (`height` x `width` pixels) under `tag` at `step`. Throws
  // std::runtime_error naming the file.
  void WriteImage(const std::string& tag, std::string_view png, int height, int width,
                  int64_t step);

  // The event file's path.
  const std::string& path() const { return path_; }

 private:
  // Stamps `event` with the wall time and appends it as one record.
  void Append(tensorflow::Event* event);

  std::string path_;
};

}  // namespace socnav::common::tensorboard
