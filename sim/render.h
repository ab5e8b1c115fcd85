#pragma once
// PNG pictures of worlds, trajectories and obstacle-map stacks (OpenCV).

#include <cstdint>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "sim/agent_state.h"
#include "sim/laser_geometry.h"
#include "sim/scenario.h"

namespace socnav::sim {

// Worlds are drawn world-y-up with the arena's w x h metres at px_per_m inside a 20 px margin,
// so the image is round(w·px_per_m) + 40 wide and round(h·px_per_m) + 40 high.

// A snapshot: arena, obstacles, agents (heading tick), goals and, when given, each agent's laser
// returns; written as PNG to `path`. Throws std::runtime_error when the file cannot be written,
// std::invalid_argument when scans is neither empty nor one (possibly empty) scan per agent.
void RenderWorldPng(const std::string& path, const ScenarioLayout& layout,
                    const std::vector<AgentState>& agents, const std::vector<Scan>& scans,
                    const config::LaserConfig& laser, double px_per_m = 50.0);

// Every agent's path over an episode (trajectories[i] = agent i's poses), starts and goals, and
// every pedestrian's (pedestrian_paths[k] = pedestrian k's positions), all in one grey.
// Throws std::invalid_argument unless there is one trajectory per layout agent and no pedestrian
// path or one per layout pedestrian, std::runtime_error when the file cannot be written.
void RenderTrajectoriesPng(const std::string& path, const ScenarioLayout& layout,
                           const std::vector<std::vector<Pose2>>& trajectories,
                           const std::vector<std::vector<Vec2>>& pedestrian_paths = {},
                           double px_per_m = 50.0);

// A frames x rows x cols binary stack overlaid in one image, older frames darker grey and the
// newest white (the paper's Fig. 5), scaled up by `scale`: a pixel takes the grey level
// 60 + 195·(k+1)/frames (integer division) of the newest frame k that sets it, else 0; a strip
// of 4·scale + 4 rows below the map holds the robot marker. Throws std::invalid_argument on a
// null stack or a non-positive size, std::runtime_error when the file cannot be written.
void RenderMapStackPng(const std::string& path, const uint8_t* stack, int frames, int rows,
                       int cols, int scale = 4);

}  // namespace socnav::sim
