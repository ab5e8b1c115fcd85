#include "modelserver/model_figure.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <system_error>

namespace socnav::modelserver {
namespace {

constexpr int kGapPx = 2;
const cv::Vec3b kGap(160, 60, 0);  // BGR

void CheckSize(std::size_t got, std::size_t want, std::size_t sample, const char* field) {
  if (got != want) {
    throw std::invalid_argument("WriteModelFigure: sample " + std::to_string(sample) + " " + field +
                                " has " + std::to_string(got) + " values, expected " +
                                std::to_string(want));
  }
}

// Draws a rows x cols grey image scaled by `scale` into `out` at (x, y).
void Paste(const cv::Mat& grey, int scale, int x, int y, cv::Mat* out) {
  cv::Mat big;
  cv::resize(grey, big, cv::Size(grey.cols * scale, grey.rows * scale), 0, 0, cv::INTER_NEAREST);
  cv::Mat bgr;
  cv::cvtColor(big, bgr, cv::COLOR_GRAY2BGR);
  bgr.copyTo((*out)(cv::Rect(x, y, bgr.cols, bgr.rows)));
}

}  // namespace

void WriteModelFigure(const std::vector<FigureSample>& samples, const replay::StackShape& shape,
                      const std::string& path, int scale) {
  if (samples.empty()) throw std::invalid_argument("WriteModelFigure: no samples");
  if (shape.voxels() == 0 || scale <= 0) {
    throw std::invalid_argument("WriteModelFigure: shape and scale must be positive");
  }
  const int rows = static_cast<int>(shape.rows), cols = static_cast<int>(shape.cols);
  const int frames = static_cast<int>(shape.frames);
  const std::size_t frame = static_cast<std::size_t>(rows) * cols;
  const int panel_w = cols * scale, panel_h = rows * scale;
  const int n = static_cast<int>(samples.size());
  cv::Mat image(n * panel_h + (n + 1) * kGapPx, 3 * panel_w + 4 * kGapPx, CV_8UC3, kGap);
  for (int i = 0; i < n; ++i) {
    const FigureSample& s = samples[i];
    CheckSize(s.history.size(), shape.voxels(), i, "history");
    CheckSize(s.truth.size(), frame, i, "truth");
    CheckSize(s.predicted.size(), frame, i, "predicted");
    cv::Mat history(rows, cols, CV_8UC1, cv::Scalar(0));
    for (int k = 0; k < frames; ++k) {
      const auto level = static_cast<uint8_t>(60 + 195 * (k + 1) / frames);
      for (std::size_t j = 0; j < frame; ++j) {
        if (s.history[k * frame + j] != 0) history.data[j] = level;
      }
    }
    cv::Mat truth(rows, cols, CV_8UC1), predicted(rows, cols, CV_8UC1);
    for (std::size_t j = 0; j < frame; ++j) {
      truth.data[j] = s.truth[j] != 0 ? 255 : 0;
      const float p = std::isfinite(s.predicted[j]) ? std::clamp(s.predicted[j], 0.0f, 1.0f) : 0;
      predicted.data[j] = static_cast<uint8_t>(std::lround(255.0f * p));
    }
    const int y = kGapPx + i * (panel_h + kGapPx);
    Paste(history, scale, kGapPx, y, &image);
    Paste(truth, scale, 2 * kGapPx + panel_w, y, &image);
    Paste(predicted, scale, 3 * kGapPx + 2 * panel_w, y, &image);
  }
  const std::filesystem::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path(), ec);
  const std::filesystem::path tmp = target.string() + ".tmp.png";
  bool written = false;
  try {
    written = cv::imwrite(tmp.string(), image);
  } catch (const cv::Exception&) {
    written = false;
  }
  if (!written) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("WriteModelFigure: cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("WriteModelFigure: cannot rename to " + path + ": " + why);
  }
}

}  // namespace socnav::modelserver
