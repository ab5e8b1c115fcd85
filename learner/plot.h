#pragma once
// Line charts as PNG (OpenCV): panels of named series against one x axis, each series with an
// optional ± band, marked points, and axes ending at round tick values. The learner's
// learning_curve.png and the paper harness's Fig. 6 use them.

#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

namespace socnav::learner {

// One line: its points in x order and, when not empty, a ± spread per point drawn as a band.
struct PlotSeries {
  std::string name;
  std::vector<cv::Point2d> points;
  std::vector<double> spread;
};

// The x axis: its label, its upper end and text to write at some x (e.g. update counts).
struct PlotAxis {
  std::string label;
  double hi = 1.0;
  std::vector<std::pair<double, std::string>> notes;
};

// A point to ring and label (e.g. the best checkpoint's evaluation).
struct PlotMarker {
  cv::Point2d at;
  std::string label;
};

// Round tick values covering [lo, hi]: the multiples of the smallest step of 1, 2, 2.5 or 5 times
// a power of ten that is at least (hi - lo) / max_intervals, from the last one <= lo to the first
// one >= hi; {lo} when hi <= lo or max_intervals < 1.
std::vector<double> RoundTicks(double lo, double hi, int max_intervals);

// Draws one panel into `area` of `img`: axes from 0 and y_lo to x.hi and y_hi, widened to the
// round ticks around them (RoundTicks, at most 5 intervals), a legend, one line per series in
// the colours of PlotColor(index), and a ring with its label at each marker.
void DrawPanel(cv::Mat* img, const cv::Rect& area, const std::string& title,
               const std::vector<PlotSeries>& series, const PlotAxis& x, double y_lo, double y_hi,
               const std::vector<PlotMarker>& markers = {});

// The colour of the series at `index` (a fixed palette, repeated).
cv::Scalar PlotColor(std::size_t index);

// Writes `img` as a PNG at `path`. Throws std::runtime_error naming the path when it cannot.
void WritePng(const cv::Mat& img, const std::string& path);

}  // namespace socnav::learner
