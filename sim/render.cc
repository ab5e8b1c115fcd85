#include "sim/render.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

namespace socnav::sim {
namespace {

constexpr int kWorldMarginPx = 20;  // around the arena; the legend sits in the top one
constexpr int kMaxSidePx = 16384;
constexpr int kShift = 4;  // sub-pixel bits for OpenCV drawing
constexpr double kSubPixel = 1 << kShift;

const cv::Scalar kBackground(255, 255, 255);
const cv::Scalar kWallColor(0, 0, 0);
const cv::Scalar kArenaOutline(200, 200, 200);
const cv::Scalar kObstacleColor(90, 90, 90);
const cv::Scalar kTextColor(40, 40, 40);
// Pedestrians: one colour for all, apart from the agents' palette and the obstacles' grey.
const cv::Scalar kPedestrianColor(150, 150, 150);

// Distinct BGR colours, agent i gets kPalette[i % size].
const cv::Scalar kPalette[] = {
    {200, 60, 20}, {30, 30, 220}, {40, 160, 40},   {0, 140, 255}, {160, 40, 160},
    {160, 160, 0}, {40, 90, 140}, {180, 105, 255}, {0, 200, 200}, {120, 120, 20},
};
constexpr int kPaletteSize = sizeof(kPalette) / sizeof(kPalette[0]);

cv::Scalar AgentColor(std::size_t i) { return kPalette[i % kPaletteSize]; }

// Halfway between `c` and white.
cv::Scalar Dimmed(const cv::Scalar& c) {
  return cv::Scalar((c[0] + 255) / 2, (c[1] + 255) / 2, (c[2] + 255) / 2);
}

// World metres to image pixels: the arena's corner (-w/2, h/2) is the top-left corner of pixel
// (kWorldMarginPx, kWorldMarginPx); OpenCV's integer coordinates are pixel centres.
class Canvas {
 public:
  Canvas(const ScenarioLayout& layout, double px_per_m) : layout_(layout), ppm_(px_per_m) {
    if (!(px_per_m > 0.0) || !std::isfinite(px_per_m)) {
      throw std::invalid_argument("render: px_per_m must be positive, got " +
                                  std::to_string(px_per_m));
    }
    if (!(layout.width > 0.0) || !(layout.height > 0.0)) {
      throw std::invalid_argument("render: layout width and height must be positive");
    }
    const double w = std::round(layout.width * ppm_) + 2 * kWorldMarginPx;
    const double h = std::round(layout.height * ppm_) + 2 * kWorldMarginPx;
    if (w > kMaxSidePx || h > kMaxSidePx) {
      throw std::invalid_argument("render: image would exceed " + std::to_string(kMaxSidePx) +
                                  " px per side; lower px_per_m");
    }
    image_ = cv::Mat(static_cast<int>(h), static_cast<int>(w), CV_8UC3, kBackground);
  }

  cv::Mat& image() { return image_; }

  // The sub-pixel point (kShift fractional bits) of world point (x, y).
  cv::Point At(double x, double y) const {
    const double u = kWorldMarginPx + (x + 0.5 * layout_.width) * ppm_ - 0.5;
    const double v = kWorldMarginPx + (0.5 * layout_.height - y) * ppm_ - 0.5;
    return cv::Point(static_cast<int>(std::lround(u * kSubPixel)),
                     static_cast<int>(std::lround(v * kSubPixel)));
  }
  cv::Point At(const Vec2& p) const { return At(p.x, p.y); }

  // A world length in sub-pixel units.
  int Len(double metres) const {
    return std::max(1, static_cast<int>(std::lround(metres * ppm_ * kSubPixel)));
  }

  // Arena border (walls, or a faint outline when open) and obstacles.
  void DrawArena() {
    const double hw = 0.5 * layout_.width, hh = 0.5 * layout_.height;
    const bool walls = layout_.walls;
    cv::rectangle(image_, At(-hw, hh), At(hw, -hh), walls ? kWallColor : kArenaOutline,
                  walls ? 3 : 1, cv::LINE_8, kShift);
    for (const Obstacle& o : layout_.obstacles) {
      if (o.shape == ObstacleShape::kCylinder) {
        cv::circle(image_, At(o.pose.x, o.pose.y), Len(o.radius), kObstacleColor, cv::FILLED,
                   cv::LINE_AA, kShift);
        continue;
      }
      const double c = std::cos(o.pose.yaw), s = std::sin(o.pose.yaw);
      std::vector<cv::Point> corners;
      for (const auto& [sx, sy] : {std::pair{1, 1}, {-1, 1}, {-1, -1}, {1, -1}}) {
        const double lx = sx * o.half_x, ly = sy * o.half_y;
        corners.push_back(At(o.pose.x + c * lx - s * ly, o.pose.y + s * lx + c * ly));
      }
      cv::fillConvexPoly(image_, corners, kObstacleColor, cv::LINE_AA, kShift);
    }
  }

  // A goal marker: a ring of `radius` with a cross through it.
  void DrawGoal(const Vec2& g, double radius, const cv::Scalar& color) {
    const int r = Len(radius);
    const cv::Point p = At(g);
    cv::circle(image_, p, r, color, 2, cv::LINE_AA, kShift);
    cv::line(image_, p - cv::Point(r, r), p + cv::Point(r, r), color, 2, cv::LINE_AA, kShift);
    cv::line(image_, p - cv::Point(r, -r), p + cv::Point(r, -r), color, 2, cv::LINE_AA, kShift);
  }

  // One line of text in the top margin.
  void DrawLegend(const std::string& text) {
    cv::putText(image_, text, cv::Point(4, kWorldMarginPx - 7), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                kTextColor, 1, cv::LINE_AA);
  }

 private:
  const ScenarioLayout& layout_;
  double ppm_;
  cv::Mat image_;
};

// `x` in the shortest form, e.g. "50" or "12.5".
std::string FormatNumber(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

// Encodes `image` as PNG and writes it to `path`.
void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) {
    throw std::runtime_error("render: PNG encoding failed for " + path);
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (out) out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (out) out.close();
  if (!out) {
    throw std::runtime_error("render: cannot write " + path + ": " + std::strerror(errno));
  }
}

// Rows below the map stack that hold the robot marker.
int MapStackMarkerStripPx(int scale) { return 4 * scale + 4; }

// Grey level of frame k of `frames` (0 = oldest): darker for older frames, 255 for the newest.
uint8_t MapStackGreyLevel(int k, int frames) {
  return static_cast<uint8_t>(60 + 195 * (k + 1) / frames);
}

}  // namespace

void RenderWorldPng(const std::string& path, const ScenarioLayout& layout,
                    const std::vector<AgentState>& agents, const std::vector<Scan>& scans,
                    const config::LaserConfig& laser, double px_per_m) {
  if (!scans.empty() && scans.size() != agents.size()) {
    throw std::invalid_argument("RenderWorldPng: scans has " + std::to_string(scans.size()) +
                                " entries for " + std::to_string(agents.size()) +
                                " agents (give none or one per agent)");
  }
  const std::vector<double> angles = BeamAngles(laser);
  for (std::size_t i = 0; i < scans.size(); ++i) {
    if (!scans[i].empty() && scans[i].size() != angles.size()) {
      throw std::invalid_argument("RenderWorldPng: scans[" + std::to_string(i) + "] has " +
                                  std::to_string(scans[i].size()) + " readings, laser has " +
                                  std::to_string(angles.size()) + " beams");
    }
  }
  Canvas canvas(layout, px_per_m);
  canvas.DrawArena();
  cv::Mat& img = canvas.image();
  int running = 0;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    canvas.DrawGoal(agents[i].goal, agents[i].radius, AgentColor(i));
  }
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const AgentState& a = agents[i];
    const cv::Point centre = canvas.At(a.pose.x, a.pose.y);
    const int r = canvas.Len(a.radius);
    const cv::Point dir(static_cast<int>(std::lround(std::cos(a.pose.yaw) * r)),
                        -static_cast<int>(std::lround(std::sin(a.pose.yaw) * r)));
    if (a.status == AgentStatus::kRunning) {
      ++running;
      cv::circle(img, centre, r, AgentColor(i), cv::FILLED, cv::LINE_AA, kShift);
      cv::line(img, centre + dir / 2, centre + dir * 3 / 2, kWallColor, 2, cv::LINE_AA, kShift);
    } else {
      const cv::Scalar dim = Dimmed(AgentColor(i));
      cv::circle(img, centre, r, dim, 2, cv::LINE_AA, kShift);
      cv::line(img, centre + dir / 2, centre + dir * 3 / 2, dim, 2, cv::LINE_AA, kShift);
    }
  }
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const Pose2& p = agents[i].pose;
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    for (std::size_t b = 0; b < scans[i].size(); ++b) {
      const double range = scans[i][b];
      if (!(range < laser.range_max_m())) continue;
      const double lx = range * std::cos(angles[b]), ly = range * std::sin(angles[b]);
      cv::circle(img, canvas.At(p.x + c * lx - s * ly, p.y + s * lx + c * ly), 2 << kShift,
                 AgentColor(i), cv::FILLED, cv::LINE_8, kShift);
    }
  }
  canvas.DrawLegend(std::to_string(agents.size()) + " agents, " + std::to_string(running) +
                    " running (hollow = finished), " + FormatNumber(px_per_m) + " px/m");
  WritePng(path, img);
}

void RenderTrajectoriesPng(const std::string& path, const ScenarioLayout& layout,
                           const std::vector<std::vector<Pose2>>& trajectories,
                           const std::vector<std::vector<Vec2>>& pedestrian_paths,
                           double px_per_m) {
  if (trajectories.size() != layout.agents.size()) {
    throw std::invalid_argument("RenderTrajectoriesPng: " + std::to_string(trajectories.size()) +
                                " trajectories for " + std::to_string(layout.agents.size()) +
                                " agents in the layout (give one per agent)");
  }
  if (!pedestrian_paths.empty() && pedestrian_paths.size() != layout.pedestrians.size()) {
    throw std::invalid_argument(
        "RenderTrajectoriesPng: " + std::to_string(pedestrian_paths.size()) +
        " pedestrian paths for " + std::to_string(layout.pedestrians.size()) +
        " pedestrians in the layout (give none or one per pedestrian)");
  }
  Canvas canvas(layout, px_per_m);
  canvas.DrawArena();
  cv::Mat& img = canvas.image();
  for (std::size_t k = 0; k < pedestrian_paths.size(); ++k) {
    const double radius = layout.pedestrians[k].radius;
    canvas.DrawGoal(layout.pedestrians[k].goal, radius, kPedestrianColor);
    if (pedestrian_paths[k].empty()) continue;
    std::vector<cv::Point> line;
    for (const Vec2& p : pedestrian_paths[k]) line.push_back(canvas.At(p));
    cv::polylines(img, line, false, kPedestrianColor, 2, cv::LINE_AA, kShift);
    cv::circle(img, line.front(), canvas.Len(0.5 * radius), kPedestrianColor, cv::FILLED,
               cv::LINE_AA, kShift);
  }
  for (std::size_t i = 0; i < trajectories.size(); ++i) {
    const cv::Scalar color = AgentColor(i);
    const double radius = layout.agents[i].radius;
    canvas.DrawGoal(layout.agents[i].goal, radius, color);
    const std::vector<Pose2>& poses = trajectories[i];
    if (poses.empty()) continue;
    std::vector<cv::Point> line;
    line.reserve(poses.size());
    for (const Pose2& p : poses) line.push_back(canvas.At(p.x, p.y));
    cv::polylines(img, line, false, color, 2, cv::LINE_AA, kShift);
    cv::circle(img, line.front(), canvas.Len(0.5 * radius), color, cv::FILLED, cv::LINE_AA, kShift);
    cv::circle(img, line.back(), 3 << kShift, color, cv::FILLED, cv::LINE_AA, kShift);
  }
  std::string legend =
      std::to_string(trajectories.size()) + " trajectories: dot = start, ring with cross = goal";
  if (!pedestrian_paths.empty()) {
    legend += "; " + std::to_string(pedestrian_paths.size()) + " pedestrians in grey";
  }
  canvas.DrawLegend(legend);
  WritePng(path, img);
}

void RenderMapStackPng(const std::string& path, const uint8_t* stack, int frames, int rows,
                       int cols, int scale) {
  if (stack == nullptr) throw std::invalid_argument("RenderMapStackPng: stack is null");
  if (frames <= 0 || rows <= 0 || cols <= 0 || scale <= 0) {
    throw std::invalid_argument(
        "RenderMapStackPng: frames, rows, cols and scale must be positive, got frames=" +
        std::to_string(frames) + " rows=" + std::to_string(rows) + " cols=" + std::to_string(cols) +
        " scale=" + std::to_string(scale));
  }
  if (static_cast<int64_t>(rows) * scale + MapStackMarkerStripPx(scale) > kMaxSidePx ||
      static_cast<int64_t>(cols) * scale > kMaxSidePx) {
    throw std::invalid_argument("RenderMapStackPng: image would exceed " +
                                std::to_string(kMaxSidePx) + " px per side; lower scale");
  }
  cv::Mat map(rows, cols, CV_8UC1, cv::Scalar(0));
  const std::size_t frame_size = static_cast<std::size_t>(rows) * cols;
  for (int k = 0; k < frames; ++k) {
    const uint8_t* frame = stack + k * frame_size;
    const uint8_t level = MapStackGreyLevel(k, frames);
    for (std::size_t j = 0; j < frame_size; ++j) {
      if (frame[j] != 0) map.data[j] = level;
    }
  }
  const int strip = MapStackMarkerStripPx(scale);
  cv::Mat image(rows * scale + strip, cols * scale, CV_8UC1, cv::Scalar(0));
  cv::resize(map, image.rowRange(0, rows * scale), image.rowRange(0, rows * scale).size(), 0, 0,
             cv::INTER_NEAREST);
  // The robot: an upward triangle centred under the map's bottom edge, inside the strip.
  const int mid = cols * scale / 2, top = rows * scale + 2, half = (strip - 4) / 2;
  const std::vector<cv::Point> robot = {
      {mid, top}, {mid - half, top + strip - 4}, {mid + half, top + strip - 4}};
  cv::fillConvexPoly(image, robot, cv::Scalar(255), cv::LINE_8);
  WritePng(path, image);
}

}  // namespace socnav::sim
