#include "learner/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace socnav::learner {

cv::Scalar PlotColor(std::size_t index) {
  static const cv::Scalar kColors[] = {{200, 80, 30},  {40, 160, 40}, {30, 30, 220},
                                       {160, 40, 160}, {0, 160, 200}, {90, 90, 90}};
  return kColors[index % std::size(kColors)];
}

std::vector<double> RoundTicks(double lo, double hi, int max_intervals) {
  if (!(hi > lo) || max_intervals < 1) return {lo};
  const double raw = (hi - lo) / max_intervals;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10.0 * power;
  for (const double m : {1.0, 2.0, 2.5, 5.0}) {
    if (m * power >= raw * (1.0 - 1e-12)) {
      step = m * power;
      break;
    }
  }
  const double first = std::floor(lo / step + 1e-9) * step;
  const double last = std::ceil(hi / step - 1e-9) * step;
  std::vector<double> ticks;
  for (int k = 0; first + k * step <= last + step * 1e-9; ++k) ticks.push_back(first + k * step);
  return ticks;
}

void DrawPanel(cv::Mat* img, const cv::Rect& area, const std::string& title,
               const std::vector<PlotSeries>& series, const PlotAxis& x, double y_lo, double y_hi,
               const std::vector<PlotMarker>& markers) {
  constexpr int kMaxIntervals = 5;
  const std::vector<double> x_ticks = RoundTicks(0.0, x.hi, kMaxIntervals);
  const std::vector<double> y_ticks = RoundTicks(y_lo, y_hi, kMaxIntervals);
  const double x_lo = x_ticks.front(), x_hi = x_ticks.back();
  y_lo = y_ticks.front();
  y_hi = y_ticks.back();
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200);
  const int left = area.x + 60, right = area.x + area.width - 20;
  const int top = area.y + 40, bottom = area.y + area.height - 50;
  const auto to_px = [&](double px, double py) {
    const double fx = x_hi > x_lo ? (px - x_lo) / (x_hi - x_lo) : 0.0;
    const double fy = y_hi > y_lo ? (std::clamp(py, y_lo, y_hi) - y_lo) / (y_hi - y_lo) : 0.0;
    return cv::Point(static_cast<int>(std::lround(left + fx * (right - left))),
                     static_cast<int>(std::lround(bottom - fy * (bottom - top))));
  };
  for (const double y : y_ticks) {
    const cv::Point p = to_px(x_lo, y);
    cv::line(*img, {left, p.y}, {right, p.y}, grey, 1);
    cv::putText(*img, fmt::format("{:.10g}", y), {area.x + 4, p.y + 4}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, black, 1, cv::LINE_AA);
  }
  for (const double at : x_ticks) {
    const cv::Point q = to_px(at, y_lo);
    const std::string label = fmt::format("{:.10g}", at);
    int baseline = 0;
    const int width = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &baseline).width;
    cv::putText(*img, label, {q.x - width / 2, bottom + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black,
                1, cv::LINE_AA);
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
  for (const PlotMarker& m : markers) {
    const cv::Point p = to_px(m.at.x, m.at.y);
    cv::circle(*img, p, 8, black, 2, cv::LINE_AA);
    cv::putText(*img, m.label, {p.x - 20, std::max(top + 12, p.y - 12)}, cv::FONT_HERSHEY_SIMPLEX,
                0.45, black, 1, cv::LINE_AA);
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
