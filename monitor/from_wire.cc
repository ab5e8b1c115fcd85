#include "monitor/from_wire.h"

namespace socnav::monitor {
namespace {

std::string Str(const char* s) { return s ? s : ""; }

}  // namespace

ProcessStats FromWire(const wire::Stats& in) {
  ProcessStats out;
  out.process = Str(in.process);
  out.role = Str(in.role);
  out.timestamp_ns = in.timestamp_ns;
  out.values.reserve(in.values._length);
  for (uint32_t i = 0; i < in.values._length; ++i) {
    out.values.emplace_back(Str(in.values._buffer[i].name), in.values._buffer[i].value);
  }
  return out;
}

EpisodeRecord FromWire(const wire::EpisodeResult& in) {
  EpisodeRecord e;
  e.actor = in.actor;
  e.world = in.world;
  e.agent = in.agent;
  e.episode = in.episode;
  e.scenario = Str(in.scenario);
  e.success = in.success;
  e.collision = in.collision;
  e.timeout = in.timeout;
  e.time_s = in.time_s;
  e.ego_score = in.ego_score;
  e.social_score = in.social_score;
  e.path_length_m = in.path_length_m;
  e.min_separation_m = in.min_separation_m;
  e.jerk = in.jerk;
  e.episode_return = in.episode_return;
  e.policy_version = in.policy_version;
  return e;
}

}  // namespace socnav::monitor
