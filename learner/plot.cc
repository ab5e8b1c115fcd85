#include "learner/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace socnav::learner {

cv::Scalar PlotColor(std::size_t index) {
  static const cv::Scalar kColors[] = {{200, 80, 30},  {40, 160, 40}, {30, 30, 220},
                                       {160, 40, 160}, {0, 160, 200}, {90, 90, 90}};
  return kColors[index % std::size(kColors)];
}

void DrawPanel(cv::Mat* img, const cv::Rect& area, const std::string& title,
               const std::vector<PlotSeries>& series, const PlotAxis& x, double y_lo, double y_hi) {
  const double x_hi = x.hi;
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200);
  const int left = area.x + 60, right = area.x + area.width - 20;
  const int top = area.y + 40, bottom = area.y + area.height - 50;
  const auto to_px = [&](double px, double py) {
    const double fx = x_hi > 0 ? px / x_hi : 0.0;
    const double fy = y_hi > y_lo ? (std::clamp(py, y_lo, y_hi) - y_lo) / (y_hi - y_lo) : 0.0;
    return cv::Point(static_cast<int>(std::lround(left + fx * (right - left))),
                     static_cast<int>(std::lround(bottom - fy * (bottom - top))));
  };
  for (int k = 0; k <= 4; ++k) {
    const double y = y_lo + (y_hi - y_lo) * k / 4.0;
    const cv::Point p = to_px(0.0, y);
    cv::line(*img, {left, p.y}, {right, p.y}, grey, 1);
    cv::putText(*img, fmt::format("{:.4g}", y), {area.x + 4, p.y + 4}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, black, 1, cv::LINE_AA);
    const cv::Point q = to_px(x_hi * k / 4.0, y_lo);
    cv::putText(*img, fmt::format("{:.0f}", x_hi * k / 4.0), {q.x - 10, bottom + 18},
                cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
  }
  // Bands first, blended at 25 %, so that every line stays visible on top of them.
  for (std::size_t c = 0; c < series.size(); ++c) {
    const PlotSeries& s = series[c];
    if (s.spread.size() != s.points.size() || s.points.size() < 2) continue;
    std::vector<cv::Point> band;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      band.push_back(to_px(s.points[i].x, s.points[i].y + s.spread[i]));
    }
    for (std::size_t i = s.points.size(); i-- > 0;) {
      band.push_back(to_px(s.points[i].x, s.points[i].y - s.spread[i]));
    }
    cv::Mat layer = img->clone();
    cv::fillPoly(layer, std::vector<std::vector<cv::Point>>{band}, PlotColor(c), cv::LINE_AA);
    cv::addWeighted(layer, 0.25, *img, 0.75, 0.0, *img);
  }
  cv::rectangle(*img, {left, top}, {right, bottom}, black, 1);
  cv::putText(*img, title, {left, area.y + 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1,
              cv::LINE_AA);
  cv::putText(*img, x.label, {(left + right) / 2 - 60, bottom + 40}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              black, 1, cv::LINE_AA);
  int last_note = -1000;
  for (const auto& [at, text] : x.notes) {
    const cv::Point p = to_px(at, y_lo);
    if (p.x - last_note < 45) continue;  // no overlapping notes
    cv::line(*img, {p.x, bottom}, {p.x, bottom - 4}, black, 1);
    cv::putText(*img, text, {p.x - 12, bottom - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.33,
                cv::Scalar(110, 110, 110), 1, cv::LINE_AA);
    last_note = p.x;
  }
  for (std::size_t c = 0; c < series.size(); ++c) {
    const cv::Scalar color = PlotColor(c);
    const std::vector<cv::Point2d>& points = series[c].points;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const cv::Point p = to_px(points[i].x, points[i].y);
      cv::circle(*img, p, 3, color, cv::FILLED, cv::LINE_AA);
      if (i > 0) cv::line(*img, to_px(points[i - 1].x, points[i - 1].y), p, color, 2, cv::LINE_AA);
    }
    const int ly = top + 10 + 18 * static_cast<int>(c);
    cv::line(*img, {right - 110, ly}, {right - 90, ly}, color, 2);
    cv::putText(*img, series[c].name, {right - 85, ly + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1,
                cv::LINE_AA);
  }
}

void WritePng(const cv::Mat& img, const std::string& path) {
  bool written = false;
  try {
    written = cv::imwrite(path, img);
  } catch (const cv::Exception&) {
    written = false;
  }
  if (!written) throw std::runtime_error(fmt::format("{}: cannot write", path));
}

}  // namespace socnav::learner
