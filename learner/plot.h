#pragma once
// Line charts as PNG (OpenCV): panels of named series against one x axis, each series with an
// optional ± band. The learner's learning_curve.png and the paper harness's Fig. 6 use them.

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

// Draws one panel into `area` of `img`: axes from (0, y_lo) to (x.hi, y_hi), a legend, one line
// per series in the colours of PlotColor(index).
void DrawPanel(cv::Mat* img, const cv::Rect& area, const std::string& title,
               const std::vector<PlotSeries>& series, const PlotAxis& x, double y_lo, double y_hi);

// The colour of the series at `index` (a fixed palette, repeated).
cv::Scalar PlotColor(std::size_t index);

// Writes `img` as a PNG at `path`. Throws std::runtime_error naming the path when it cannot.
void WritePng(const cv::Mat& img, const std::string& path);

}  // namespace socnav::learner
