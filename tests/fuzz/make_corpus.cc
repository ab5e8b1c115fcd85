// socnav_make_fuzz_corpus: the seed corpus of every libFuzzer target (tests/fuzz/corpus/<target>/),
// valid inputs made with the project's own encoders (BatchEncoder, BorrowToWire, EncodeImagined,
// EncodeStepBatch, EncodeWatermarks, SegmentLog, MakeBundle, ConfigToText), and the check that a
// corpus still holds only valid inputs (ctest Fuzz.CorpusIsValid). A valid input is one its target
// takes down the accepting path: the batch validates and decodes, the log replays its records,
// the bundle's checksum holds, the config loads. The FuzzedDataProvider targets' inputs are written
// through FdpWriter with the targets' own Visit (the *_input.h headers), read back through
// FdpReader and must come out the same.
//
// Usage: socnav_make_fuzz_corpus OUT_DIR        (re)writes OUT_DIR/<target>/ for every target
//        socnav_make_fuzz_corpus --check DIR    fails unless every target has a non-empty
//                                                DIR/<target>/ of valid inputs only
// tests/fuzz/make_corpus.sh builds it in the fuzz preset and rewrites tests/fuzz/corpus.

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "common/config_loader.h"
#include "common/dds/wire_codec.h"
#include "common/step_record.h"
#include "replay/imagined_codec.h"
#include "replay/log_codec.h"
#include "replay/sample.h"
#include "replay/sample_batch.h"
#include "replay/sample_wire.h"
#include "replay/segment_log.h"
#include "sim/encoders.h"
#include "tests/fuzz/fdp_io.h"
#include "tests/fuzz/imagined_input.h"
#include "tests/fuzz/sample_reply_input.h"
#include "tests/fuzz/transition_batch_input.h"

#ifdef SOCNAV_FUZZ_TORCH
#include <torch/torch.h>

#include "common/weights/tensor_bundle.h"
#endif

namespace {

namespace fs = std::filesystem;
namespace replay = socnav::replay;
namespace dds = socnav::common::dds;
namespace fuzz = socnav::fuzz;
using socnav::common::StepRecord;

// Why `bytes` is not a valid input of a target, or nullopt.
using Problem = std::optional<std::string>;
using Samples = std::vector<std::pair<std::string, std::string>>;  // file name, bytes

struct Target {
  std::function<Samples()> make;
  std::function<Problem(const std::string&)> check;
};

// --- inputs shared by several targets ---

// Steps 0 .. steps-1 of one episode, as an actor records them: `beams` ranges of at most
// max_mm, poses, velocities and goals within [-2, 2] (what FdpWriter writes exactly), the
// last step terminal or truncated as asked.
std::vector<StepRecord> Episode(uint32_t actor, uint32_t world, uint32_t agent, uint64_t episode,
                                uint32_t steps, uint32_t beams, uint16_t max_mm, bool terminal,
                                bool truncated, uint64_t policy_version) {
  std::vector<StepRecord> records(steps);
  for (uint32_t k = 0; k < steps; ++k) {
    StepRecord& r = records[k];
    r.actor = actor;
    r.world = world;
    r.agent = agent;
    r.episode = episode;
    r.step = k;
    r.scan_mm.resize(beams);
    for (uint32_t b = 0; b < beams; ++b) {
      r.scan_mm[b] = static_cast<uint16_t>((300 + 97 * b + 13 * k) % (uint32_t{max_mm} + 1));
    }
    r.pose = {0.1f * k, 0.05f * k, 0.02f * k};
    r.velocity = {0.5f, 0.1f};
    r.goal_local = {1.5f - 0.1f * k, 0.3f};
    if (k > 0) {
      r.action = {0.5f, -0.25f};
      r.reward = -0.01f;
      r.policy_version = policy_version;
    }
  }
  if (steps > 0) {
    records.back().terminal = terminal;
    records.back().truncated = truncated;
    if (terminal) records.back().reward = 1.0f;
  }
  return records;
}

std::vector<StepRecord> Join(std::vector<StepRecord> a, const std::vector<StepRecord>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// One imagined item of `shape` with a deterministic pattern of occupied voxels.
replay::ImaginedTransitionData ImaginedItem(const replay::StackShape& shape, uint32_t seed) {
  replay::ImaginedTransitionData item;
  item.stack.resize(shape.voxels());
  item.next_stack.resize(shape.voxels());
  uint32_t state = seed * 2654435761u + 1;
  for (std::size_t i = 0; i < shape.voxels(); ++i) {
    state = state * 1664525u + 1013904223u;
    item.stack[i] = (state >> 28) < 3 ? 1 : 0;
    item.next_stack[i] = (state >> 24 & 15) < 3 ? 1 : 0;
  }
  item.velocity = {0.4f, -0.1f};
  item.goal = {0.8f, 0.2f};
  item.action = {0.25f, 0.75f};
  item.reward = -0.02f;
  item.next_velocity = {0.45f, -0.05f};
  item.next_goal = {0.75f, 0.2f};
  item.terminal = seed % 2 == 1;
  return item;
}

// A FuzzedDataProvider input read back: it must take every byte and write out the same.
template <class Input>
Problem ReadExactly(const std::string& bytes, Input* out) {
  fuzz::FdpReader reader(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  fuzz::Visit(reader, *out);
  if (reader.remaining() != 0) {
    return std::to_string(reader.remaining()) + " bytes left after reading the input";
  }
  Input copy = *out;
  fuzz::FdpWriter writer;
  fuzz::Visit(writer, copy);
  if (writer.Bytes() != bytes) return std::string("reads back as another input");
  return std::nullopt;
}

template <class Input>
std::string Write(Input input) {
  fuzz::FdpWriter writer;
  fuzz::Visit(writer, input);
  return writer.Bytes();
}

// --- transition_batch: TransitionBatch samples as BatchEncoder makes them ---

fuzz::BatchInput FromWire(const socnav::wire::TransitionBatch& b) {
  auto copy = [](const auto& seq, auto* out) {
    out->assign(seq._buffer, seq._buffer + seq._length);
  };
  fuzz::BatchInput in;
  in.actor = b.actor;
  in.sequence_number = b.sequence_number;
  in.beams = b.beams;
  copy(b.world, &in.world);
  copy(b.agent, &in.agent);
  copy(b.step, &in.step);
  copy(b.episode, &in.episode);
  copy(b.policy_version, &in.policy_version);
  copy(b.pose, &in.pose);
  copy(b.velocity, &in.velocity);
  copy(b.goal_local, &in.goal);
  copy(b.action, &in.action);
  copy(b.reward, &in.reward);
  copy(b.terminal, &in.terminal);
  copy(b.truncated, &in.truncated);
  copy(b.scan_mm, &in.scan_mm);
  return in;
}

Samples TransitionBatchSamples() {
  // The target reads scan ranges as integers in [0, 8] and step counts up to kBatchMaxSteps.
  constexpr uint32_t kBeams = fuzz::kBatchBeams;
  dds::BatchEncoder encoder;
  auto sample = [&](uint32_t actor, uint64_t sequence, const std::vector<StepRecord>& steps) {
    return Write(FromWire(encoder.Encode(actor, sequence, steps)));
  };
  return {
      {"one-step", sample(0, 1, Episode(0, 0, 0, 0, 1, kBeams, 8, false, false, 0))},
      {"three-steps-terminal", sample(1, 2, Episode(1, 0, 2, 3, 3, kBeams, 8, true, false, 2))},
      {"two-agents-truncated", sample(3, 3,
                                      Join(Episode(3, 1, 0, 5, 3, kBeams, 8, false, true, 4),
                                           Episode(3, 1, 1, 6, 3, kBeams, 8, false, true, 4)))},
  };
}

Problem CheckTransitionBatch(const std::string& bytes) {
  fuzz::BatchInput input;
  if (Problem p = ReadExactly(bytes, &input)) return p;
  const socnav::wire::TransitionBatch batch = fuzz::BorrowBatch(input);
  if (auto reason = dds::ValidateBatch(batch, fuzz::BatchLimits())) return "rejected: " + *reason;
  std::vector<StepRecord> records;
  dds::DecodeBatch(batch, &records);
  if (records.empty() || records.size() != dds::StepCount(batch)) return std::string("no steps");
  return std::nullopt;
}

// --- sample_reply: SampleReply items as the replay server fills them (BorrowToWire) ---

// Transition k (>= 1) of `episode`, as the replay samples it: records max(0, k - F) .. k.
replay::TransitionSample Transition(const std::vector<StepRecord>& episode, uint32_t k,
                                    uint64_t key) {
  replay::TransitionSample s;
  s.key = key;
  s.step = k;
  const uint32_t first = k > fuzz::kReplyFrames ? k - fuzz::kReplyFrames : 0;
  for (uint32_t i = first; i <= k; ++i) s.frames.push_back({episode[i].scan_mm, episode[i].pose});
  s.obs_velocity = episode[k - 1].velocity;
  s.obs_goal = episode[k - 1].goal_local;
  s.next_velocity = episode[k].velocity;
  s.next_goal = episode[k].goal_local;
  s.action = episode[k].action;
  s.reward = episode[k].reward;
  s.terminal = episode[k].terminal;
  s.truncated = episode[k].truncated;
  s.policy_version = episode[k].policy_version;
  return s;
}

fuzz::ReplyInput::Transition FromWire(const socnav::wire::SampledTransition& w) {
  fuzz::ReplyInput::Transition t;
  for (uint32_t i = 0; i < w.frames._length; ++i) {
    const socnav::wire::ScanFrame& f = w.frames._buffer[i];
    fuzz::ReplyInput::Frame frame;
    frame.scan_mm.assign(f.scan_mm._buffer, f.scan_mm._buffer + f.scan_mm._length);
    std::copy(std::begin(f.pose), std::end(f.pose), frame.pose);
    t.frames.push_back(std::move(frame));
  }
  std::copy(std::begin(w.obs_velocity), std::end(w.obs_velocity), t.obs_velocity);
  std::copy(std::begin(w.obs_goal), std::end(w.obs_goal), t.obs_goal);
  std::copy(std::begin(w.next_velocity), std::end(w.next_velocity), t.next_velocity);
  std::copy(std::begin(w.next_goal), std::end(w.next_goal), t.next_goal);
  std::copy(std::begin(w.action), std::end(w.action), t.action);
  t.reward = w.reward;
  t.terminal = w.terminal;
  t.truncated = w.truncated;
  t.policy_version = w.policy_version;
  t.key = w.key;
  return t;
}

std::string Reply(const std::vector<replay::TransitionSample>& samples,
                  const std::vector<replay::ImaginedTransitionData>& imagined, std::string error,
                  uint64_t env_inserts) {
  fuzz::ReplyInput input;
  for (const replay::TransitionSample& s : samples) {
    std::vector<socnav::wire::ScanFrame> frames;
    socnav::wire::SampledTransition wire{};
    replay::BorrowToWire(s, &frames, &wire);
    input.items.push_back(FromWire(wire));
  }
  uint64_t version = 1;
  for (const replay::ImaginedTransitionData& item : imagined) {
    input.imagined.push_back({replay::EncodeImagined(fuzz::kReplyShape, item), version, version});
    ++version;
  }
  input.error = std::move(error);
  input.env_inserts = env_inserts;
  return Write(std::move(input));
}

Samples SampleReplySamples() {
  const std::vector<StepRecord> episode =
      Episode(0, 0, 1, 2, 4, fuzz::kReplyBeams, 4000, true, false, 3);
  return {
      {"two-transitions",
       Reply({Transition(episode, 1, 11), Transition(episode, 2, 12)}, {}, "", 4)},
      {"three-transitions-terminal",
       Reply({Transition(episode, 1, 21), Transition(episode, 2, 22), Transition(episode, 3, 23)},
             {}, "", 40)},
      {"two-imagined",
       Reply({}, {ImaginedItem(fuzz::kReplyShape, 1), ImaginedItem(fuzz::kReplyShape, 2)}, "",
             1000)},
      {"not-served", Reply({}, {}, "min_size: 0/100", 0)},
  };
}

Problem CheckSampleReply(const std::string& bytes) {
  fuzz::ReplyInput input;
  if (Problem p = ReadExactly(bytes, &input)) return p;
  static const fuzz::ReplyClient client;
  const fuzz::WireReply wire_reply(input);
  const replay::SampleBatch batch = replay::SampleBatchFromWire(wire_reply.reply(), "env");
  if (auto reason = replay::ValidateSampleBatch(batch, client.limits))
    return "rejected: " + *reason;
  const socnav::sim::ObstacleMapEncoder encoder(client.cfg.map(), client.cfg.laser());
  std::vector<uint8_t> obs(client.limits.shape.voxels()), next(obs.size());
  try {
    for (const replay::TransitionSample& t : batch.transitions) {
      replay::RebuildStacks(t, encoder, client.cfg.laser(), obs.data(), next.data());
    }
    for (const replay::ImaginedItem& item : batch.imagined) {
      replay::DecodeImagined(client.limits.shape, item.data);
    }
  } catch (const std::exception& e) {
    return std::string("not usable: ") + e.what();
  }
  return std::nullopt;
}

// --- imagined: EncodeImagined items of small shapes ---

Samples ImaginedSamples() {
  Samples out;
  const std::vector<std::pair<std::string, replay::StackShape>> shapes = {{"1x1x1", {1, 1, 1}},
                                                                          {"2x16x16", {2, 16, 16}},
                                                                          {"3x5x7", {3, 5, 7}},
                                                                          {"4x16x16", {4, 16, 16}}};
  uint32_t seed = 0;
  for (const auto& [name, shape] : shapes) {
    out.emplace_back("shape-" + name,
                     Write(fuzz::ImaginedInput{
                         shape, replay::EncodeImagined(shape, ImaginedItem(shape, seed++))}));
  }
  return out;
}

Problem CheckImagined(const std::string& bytes) {
  fuzz::ImaginedInput input;
  if (Problem p = ReadExactly(bytes, &input)) return p;
  try {
    const replay::ImaginedTransitionData item = replay::DecodeImagined(input.shape, input.bytes);
    if (replay::EncodeImagined(input.shape, item) != input.bytes) {
      return std::string("does not encode back to its bytes");
    }
  } catch (const replay::ImaginedCodecError& e) {
    return std::string("rejected: ") + e.what();
  }
  return std::nullopt;
}

// --- log_codec: segment log payloads ---

Samples LogCodecSamples() {
  return {
      {"batch-one-step",
       replay::EncodeStepBatch(0, 1, Episode(0, 0, 0, 0, 1, 90, 4000, false, false, 0))},
      {"batch-five-steps-terminal",
       replay::EncodeStepBatch(2, 7, Episode(2, 1, 3, 9, 5, 8, 4000, true, false, 6))},
      {"batch-two-agents",
       replay::EncodeStepBatch(1, 3,
                               Join(Episode(1, 0, 0, 4, 2, 8, 4000, false, true, 1),
                                    Episode(1, 0, 1, 5, 2, 8, 4000, false, false, 1)))},
      {"batch-empty-scan",
       replay::EncodeStepBatch(0, 2, Episode(0, 0, 0, 1, 2, 0, 0, false, false, 0))},
      {"watermarks-none", replay::EncodeWatermarks({})},
      {"watermarks-three-actors", replay::EncodeWatermarks({{0, 12}, {1, 7}, {3, 1}})},
  };
}

// Why `payload` does not decode, or nullopt (as the log_codec target and replay recovery read it).
Problem PayloadProblem(std::string_view payload) {
  try {
    if (replay::PeekPayloadKind(payload) == replay::PayloadKind::kStepBatch) {
      const replay::StepBatch batch = replay::DecodeStepBatch(payload);
      if (replay::EncodeStepBatch(batch.actor, batch.sequence, batch.records) != payload) {
        return std::string("does not encode back to its bytes");
      }
    } else {
      replay::DecodeWatermarks(payload);
    }
  } catch (const replay::CodecError& e) {
    return std::string("rejected: ") + e.what();
  }
  return std::nullopt;
}

Problem CheckLogCodec(const std::string& bytes) { return PayloadProblem(bytes); }

// --- segment_log: segment files as SegmentLog writes them ---

// This process's scratch directories' parent (removed at exit).
fs::path ScratchRoot() {
  static const fs::path root =
      fs::temp_directory_path() / ("socnav_make_fuzz_corpus_" + std::to_string(::getpid()));
  return root;
}

// A scratch directory of this process, emptied.
fs::path Scratch(const std::string& name) {
  const fs::path dir = ScratchRoot() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The one segment file a log of `payloads` (after an optional preamble) consists of.
std::string Segment(const std::vector<std::string>& payloads, const std::string& preamble) {
  const fs::path dir = Scratch("segment");
  replay::SegmentLogOptions options;
  options.directory = dir.string();
  options.fsync = false;
  if (!preamble.empty()) options.segment_preamble = [preamble] { return preamble; };
  replay::RecoveryReport report;
  {
    const auto log = replay::SegmentLog::Open(
        options, [](const auto&, std::string_view) {}, &report);
    for (const std::string& p : payloads) log->Append(p);
  }
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) files.push_back(e.path());
  if (files.size() != 1) throw std::runtime_error("expected one segment file");
  std::string bytes = ReadFile(files[0]);
  fs::remove_all(dir);
  return bytes;
}

Samples SegmentLogSamples() {
  const std::string first =
      replay::EncodeStepBatch(0, 1, Episode(0, 0, 0, 0, 2, 8, 4000, false, false, 0));
  const std::string second =
      replay::EncodeStepBatch(0, 2, Episode(0, 0, 0, 0, 3, 8, 4000, true, false, 1));
  const std::string third =
      replay::EncodeStepBatch(1, 1, Episode(1, 0, 0, 0, 1, 8, 4000, false, false, 0));
  const std::string watermarks = replay::EncodeWatermarks({{0, 2}, {1, 1}});
  const std::string preamble = replay::EncodeWatermarks({{0, 0}});
  const std::string log = Segment({first, second, third, watermarks}, preamble);
  // Torn: the last record lost its final bytes (a crash mid-write); corrupt: the second
  // record's payload damaged (its CRC-32 fails, valid records follow).
  const std::string torn = log.substr(0, log.size() - 7);
  std::string corrupt = log;
  const std::size_t second_payload = 16 + (12 + preamble.size()) + (12 + first.size()) + 12;
  corrupt[second_payload + 20] = static_cast<char>(corrupt[second_payload + 20] ^ 0x5a);
  return {
      {"one-batch", Segment({first}, "")},
      {"preamble-batches-watermarks", log},
      {"torn-tail", torn},
      {"corrupt-record", corrupt},
  };
}

Problem CheckSegmentLog(const std::string& bytes) {
  // As segment_log_fuzz.cc: a segment header in front unless the first byte is odd.
  if (bytes.empty() || static_cast<uint8_t>(bytes[0]) % 2 == 0)
    return std::string("first byte even: the target adds a header");
  const fs::path dir = Scratch("check");
  {
    std::ofstream out(dir / "segment-00000000000000000001.log", std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  replay::SegmentLogOptions options;
  options.directory = dir.string();
  options.fsync = false;
  replay::RecoveryReport report;
  Problem problem;
  try {
    replay::SegmentLog::Open(
        options,
        [&](const replay::LogPosition&, std::string_view payload) {
          if (!problem) problem = PayloadProblem(payload);
        },
        &report);
  } catch (const replay::SegmentLogError& e) {
    problem = std::string("not a log: ") + e.what();
  }
  fs::remove_all(dir);
  if (!problem && report.records == 0) problem = std::string("no records");
  return problem;
}

// --- tensor_bundle: bundles of the target's module (Linear 3 -> 2) and its Adam optimizer ---

#ifdef SOCNAV_FUZZ_TORCH
namespace weights = socnav::common::weights;

Samples TensorBundleSamples() {
  torch::manual_seed(7);
  torch::nn::Linear net(torch::nn::LinearOptions(3, 2));
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-3));
  const uint64_t hash = weights::ArchitectureHash(*net);
  auto bundle = [&](uint64_t version, bool with_adam) {
    std::vector<socnav::bundle::Entry> entries = {weights::ModuleEntry("net", *net)};
    if (with_adam) entries.push_back(weights::AdamEntry("adam", adam));
    return weights::SerializeBundle(weights::MakeBundle("fuzz.linear", hash, version, entries));
  };
  Samples out = {{"net-and-fresh-adam", bundle(1, true)}, {"net-only", bundle(1, false)}};
  adam.zero_grad();
  net->forward(torch::ones({4, 3})).sum().backward();
  adam.step();
  out.emplace_back("net-and-stepped-adam", bundle(2, true));
  return out;
}

Problem CheckTensorBundle(const std::string& bytes) {
  try {
    weights::ParseBundle(bytes);
  } catch (const weights::BundleError& e) {
    return std::string("rejected: ") + e.what();
  }
  return std::nullopt;
}
#endif

// --- config: the deploy presets, rendered and with method overlays ---

std::string SourceFile(const std::string& relative) {
  return ReadFile(fs::path(SOCNAV_SOURCE_DIR) / relative);
}

Samples ConfigSamples() {
  Samples out;
  for (const std::string preset : {"smoke", "quickstart", "lite", "paper"}) {
    out.emplace_back(
        preset + "-rendered.textproto",
        socnav::common::ConfigToText(socnav::common::LoadConfig(
            std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/" + preset + ".textproto")));
  }
  // The overlay form (a base, then "# socnav-overlay" layers), which the presets alone lack.
  const std::string base = SourceFile("deploy/configs/quickstart.textproto");
  for (const std::string method : {"fdmca", "ours-wo-20"}) {
    out.emplace_back("quickstart-overlay-" + method + ".textproto",
                     base + "\n# socnav-overlay\n" +
                         SourceFile("deploy/configs/methods/" + method + ".textproto"));
  }
  return out;
}

Problem CheckConfig(const std::string& bytes) {
  try {
    socnav::common::ParseConfig(bytes, "corpus.textproto");
  } catch (const socnav::common::ConfigError& e) {
    return std::string("rejected: ") + e.what();
  }
  return std::nullopt;
}

const std::map<std::string, Target>& Targets() {
  static const std::map<std::string, Target> targets = {
      {"config", {ConfigSamples, CheckConfig}},
      {"imagined", {ImaginedSamples, CheckImagined}},
      {"log_codec", {LogCodecSamples, CheckLogCodec}},
      {"sample_reply", {SampleReplySamples, CheckSampleReply}},
      {"segment_log", {SegmentLogSamples, CheckSegmentLog}},
#ifdef SOCNAV_FUZZ_TORCH
      {"tensor_bundle", {TensorBundleSamples, CheckTensorBundle}},
#endif
      {"transition_batch", {TransitionBatchSamples, CheckTransitionBatch}},
  };
  return targets;
}

int Generate(const fs::path& out_dir) {
  for (const auto& [name, target] : Targets()) {
    const Samples samples = target.make();
    for (const auto& [file, bytes] : samples) {
      if (Problem p = target.check(bytes)) {
        std::fprintf(stderr, "%s/%s: made an invalid input: %s\n", name.c_str(), file.c_str(),
                     p->c_str());
        return 1;
      }
    }
    const fs::path dir = out_dir / name;
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::size_t total = 0;
    for (const auto& [file, bytes] : samples) {
      std::ofstream out(dir / file, std::ios::binary);
      out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      if (!out) throw std::runtime_error("cannot write " + (dir / file).string());
      total += bytes.size();
    }
    std::printf("%s: %zu files, %zu bytes\n", name.c_str(), samples.size(), total);
  }
  return 0;
}

int Check(const fs::path& dir) {
  int failures = 0;
  for (const auto& [name, target] : Targets()) {
    std::size_t files = 0;
    if (fs::is_directory(dir / name)) {
      for (const fs::directory_entry& e : fs::directory_iterator(dir / name)) {
        ++files;
        if (Problem p = target.check(ReadFile(e.path()))) {
          std::fprintf(stderr, "%s: not a valid input: %s\n", e.path().c_str(), p->c_str());
          ++failures;
        }
      }
    }
    if (files == 0) {
      std::fprintf(stderr, "%s: no seed inputs (run tests/fuzz/make_corpus.sh)\n",
                   (dir / name).c_str());
      ++failures;
    } else {
      std::printf("%s: %zu valid inputs\n", name.c_str(), files);
    }
  }
  return failures == 0 ? 0 : 1;
}

int Run(int argc, char** argv) {
  if (argc == 3 && std::string_view(argv[1]) == "--check") return Check(argv[2]);
  if (argc == 2 && argv[1][0] != '-') return Generate(argv[1]);
  std::fprintf(stderr, "usage: %s OUT_DIR | --check DIR\n", argv[0]);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int status = 1;
  try {
    status = Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav_make_fuzz_corpus: %s\n", e.what());
  }
  std::error_code ignored;
  fs::remove_all(ScratchRoot(), ignored);
  return status;
}
