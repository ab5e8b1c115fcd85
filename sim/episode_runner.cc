#include "sim/episode_runner.h"

#include <fmt/format.h>

#include <filesystem>
#include <random>

#include "common/config_loader.h"
#include "common/text_file.h"
#include "sim/crowd_env.h"
#include "sim/encoders.h"
#include "sim/render.h"
#include "sim/scripted_policy.h"

namespace socnav::sim {
namespace {

void WriteText(const std::filesystem::path& path, const std::string& text,
               std::vector<std::string>* files) {
  common::WriteTextFile(path.string(), text);
  files->push_back(path.string());
}

std::string EpisodesCsv(const std::vector<EpisodeMetrics>& episodes) {
  std::string csv =
      "scenario,success,collision,timeout,time_s,ego_score,social_score,path_length_m,"
      "min_separation_m,jerk,steps,pedestrian_collision\n";
  for (const EpisodeMetrics& m : episodes) {
    csv += fmt::format("{},{},{},{},{:.2f},{:.2f},{:.2f},{:.3f},{:.3f},{:.4f},{},{}\n", m.scenario,
                       int(m.success), int(m.collision), int(m.timeout), m.time_s, m.ego_score,
                       m.social_score, m.path_length_m, m.min_separation_m, m.jerk, m.steps,
                       int(m.pedestrian_collision));
  }
  return csv;
}

}  // namespace

EpisodeRunReport RunEpisodes(const EpisodeRunOptions& options) {
  namespace fs = std::filesystem;
  const config::Config& cfg = options.cfg;
  const fs::path out_dir(options.out_dir);
  std::error_code ec;
  fs::create_directories(out_dir / "png", ec);
  if (ec)
    throw std::runtime_error(fmt::format("{}: cannot create: {}", out_dir.string(), ec.message()));

  EpisodeRunReport report;
  WriteText(out_dir / "config.textproto", common::ConfigToText(cfg), &report.files);
  CrowdEnv env(cfg, options.seed);
  std::mt19937_64 policy_rng(options.seed ^ 0x9e3779b97f4a7c15ULL);
  const VelocityLimits limits = LimitsFromConfig(cfg.sim());
  const ObstacleMapEncoder map_encoder(cfg.map(), cfg.laser());
  const auto stack_shape = map_encoder.shape();
  std::vector<uint8_t> stack(stack_shape[0] * stack_shape[1] * stack_shape[2]);

  for (config::ScenarioKind kind : options.scenarios) {
    for (uint32_t episode = 0; episode < options.episodes; ++episode) {
      env.Reset(kind);
      const bool pictures = episode < options.png_episodes;
      const std::string stem =
          (out_dir / "png" / fmt::format("{}_ep{:02d}", env.scenario(), episode)).string();
      std::vector<std::vector<Pose2>> trajectories(env.num_agents());
      std::vector<std::vector<Vec2>> pedestrian_paths(env.world().pedestrians().size());
      std::vector<Velocity> commands(env.num_agents());
      const std::size_t snapshot_step = static_cast<std::size_t>(2.0 / cfg.sim().step_s());
      for (std::size_t step = 0; !env.done(); ++step) {
        for (std::size_t i = 0; i < env.num_agents(); ++i) {
          trajectories[i].push_back(env.world().agents()[i].pose);
          switch (options.policy) {
            case ScriptedPolicy::kRandom:
              commands[i] = RandomCommand(policy_rng, limits);
              break;
            case ScriptedPolicy::kGoalSeeking:
              commands[i] = GoalSeekingCommand(env.observation(i), cfg.laser(), limits);
              break;
            case ScriptedPolicy::kStandStill:
              commands[i] = Velocity{};
              break;
          }
        }
        for (std::size_t k = 0; k < pedestrian_paths.size(); ++k) {
          pedestrian_paths[k].push_back(env.world().pedestrians()[k].position);
        }
        if (pictures && step == snapshot_step) {
          std::vector<Scan> scans;
          for (std::size_t i = 0; i < env.num_agents(); ++i)
            scans.push_back(env.observation(i).scan);
          RenderWorldPng(stem + "_world.png", env.world().layout(), env.world().agents(), scans,
                         cfg.laser());
          map_encoder.EncodeBinary(env.Window(0), stack.data());
          RenderMapStackPng(stem + "_mapstack.png", stack.data(), int(stack_shape[0]),
                            int(stack_shape[1]), int(stack_shape[2]));
          report.files.push_back(stem + "_world.png");
          report.files.push_back(stem + "_mapstack.png");
        }
        env.Step(commands);
      }
      if (pictures) {
        RenderTrajectoriesPng(stem + "_trajectories.png", env.world().layout(), trajectories,
                              pedestrian_paths);
        report.files.push_back(stem + "_trajectories.png");
      }
      for (EpisodeMetrics& m : env.EpisodeResults()) report.episodes.push_back(std::move(m));
    }
  }
  report.summary = Summarize(report.episodes);
  report.table = FormatTable(report.summary, cfg.metrics());
  WriteText(out_dir / "results.txt", report.table, &report.files);
  WriteText(out_dir / "results.csv", FormatCsv(report.summary), &report.files);
  WriteText(out_dir / "episodes.csv", EpisodesCsv(report.episodes), &report.files);
  return report;
}

}  // namespace socnav::sim
