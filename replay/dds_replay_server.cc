#include "replay/dds_replay_server.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <exception>
#include <numeric>
#include <optional>
#include <string_view>
#include <utility>
#include <variant>

#include "common/dds/batching_reader.h"
#include "common/dds/dds_error.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/stats_publisher.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"
#include "replay/sample_wire.h"

namespace socnav::replay {
namespace {

namespace dds = common::dds;
using std::chrono::milliseconds;

// How long a loop waits for data before it looks at the stop flag again.
constexpr milliseconds kPoll{100};
// How often parked sample requests (held back by a rate limiter) are tried again.
constexpr milliseconds kParkedPoll{2};
// The most transition batches one ingest pass takes (and stores with one fsync).
constexpr std::size_t kIngestTake = 256;
// The most transitions one reply may carry (a reply of 4096 is about 30 MB).
constexpr uint32_t kMaxBatchSize = 4096;
// Reply writers kept (one per client id): a stream of new client ids cannot grow them further.
constexpr std::size_t kMaxReplyWriters = 64;
// The most imagined bytes one reply may carry (1047 items at the default map size).
constexpr std::size_t kMaxImaginedReplyBytes = std::size_t{32} << 20;

// A C string field pointing at `s` (dds_write only reads it).
char* CString(const std::string& s) { return const_cast<char*>(s.c_str()); }

}  // namespace

struct DdsReplayServer::ReplyWriter {
  std::unique_ptr<dds::Writer<wire::SampleReply>> writer;
  std::chrono::steady_clock::time_point created;
  uint64_t last_used = 0;  // the server's reply count when it was last written
};

struct DdsReplayServer::Endpoints {
  Endpoints(const dds::Participant& p, const std::string& process)
      : batches_topic(p),
        watermarks_topic(p),
        requests_topic(p),
        replies_topic(p),
        imagined_topic(p),
        batches(p, batches_topic, dds::qos::Transitions(), kIngestTake),
        watermarks(p, watermarks_topic, dds::qos::Watermarks()),
        requests(p, requests_topic, dds::qos::RequestReply(dds::qos::kAllClientsPartition)),
        stats(p, process, "replay"),
        imagined(p, imagined_topic, dds::qos::Imagined()) {}

  dds::Topic<wire::TransitionBatch> batches_topic;
  dds::Topic<wire::Watermark> watermarks_topic;
  dds::Topic<wire::SampleRequest> requests_topic;
  dds::Topic<wire::SampleReply> replies_topic;
  dds::Topic<wire::ImaginedBatch> imagined_topic;
  dds::BatchingReader<wire::TransitionBatch> batches;
  dds::Writer<wire::Watermark> watermarks;
  dds::Reader<wire::SampleRequest> requests;
  dds::StatsPublisher stats;
  dds::Reader<wire::ImaginedBatch> imagined;
  // One reply writer per client partition, at most kMaxReplyWriters (the least recently used
  // goes); used by the request thread only.
  std::map<std::string, ReplyWriter> replies;
  uint64_t replies_written = 0;
};

DdsReplayServer::DdsReplayServer(const config::Config& cfg, ReplayService* service,
                                 const common::dds::Participant& participant,
                                 DdsReplayServerOptions options)
    : service_(service),
      participant_(participant),
      options_(std::move(options)),
      beams_(cfg.laser().beams()),
      shape_{cfg.map().frames(), cfg.map().rows(), cfg.map().cols()},
      endpoints_(std::make_unique<Endpoints>(participant, options_.process)),
      ingest_queue_(service, options_.reorder_max_per_actor),
      rng_(options_.seed),
      last_time_(std::chrono::steady_clock::now()) {
  const ServiceCounters c = service_->Counters();
  last_inserts_ = c.env.inserts;
  last_model_inserts_ = c.model.inserts;
  last_samples_ = c.env.samples + c.model.samples;
  for (const auto& [actor, sequence] : c.watermarks) PublishWatermark(actor, sequence);
  ingest_ = std::thread([this] { IngestLoop(); });
  imagined_ = std::thread([this] { ImaginedLoop(); });
  requests_ = std::thread([this] { RequestLoop(); });
  stats_ = std::thread([this] { StatsLoop(); });
}

DdsReplayServer::~DdsReplayServer() { Stop(); }

void DdsReplayServer::Stop() {
  stop_ = true;
  service_->Cancel();
  for (std::thread* t : {&ingest_, &imagined_, &requests_, &stats_}) {
    if (t->joinable()) t->join();
  }
}

DdsReplayServerCounters DdsReplayServer::counters() const {
  common::MutexLock lock(mu_);
  return counters_;
}

void DdsReplayServer::IngestLoop() {
  while (!stop_) {
    const dds::Samples<wire::TransitionBatch>& taken = endpoints_->batches.Pop(kPoll);
    if (taken.size() == 0) continue;
    for (std::size_t i = 0; i < taken.size() && !stop_; ++i) {
      if (taken.valid(i)) HandleBatch(taken[i]);
    }
    CommitQueued();
  }
}

void DdsReplayServer::HandleBatch(const wire::TransitionBatch& batch) {
  {
    common::MutexLock lock(mu_);
    ++counters_.batches_received;
  }
  dds::StepLimits limits;
  limits.beams = beams_;
  limits.known_policy_version = options_.known_policy_version;
  if (const auto reason = dds::ValidateBatch(batch, limits)) {
    spdlog::warn("dropped batch {} of actor {}: {}", batch.sequence_number, batch.actor, *reason);
    ingest_queue_.Skip(batch.actor, batch.sequence_number);
    common::MutexLock lock(mu_);
    ++counters_.dropped[dds::ReasonKind(*reason)];
    counters_.reorder = ingest_queue_.reorder_counters();
    return;
  }
  ingest_queue_.Add(
      batch.actor, batch.sequence_number,
      [&batch](std::vector<common::StepRecord>* records) { dds::DecodeBatch(batch, records); });
  common::MutexLock lock(mu_);
  counters_.reorder = ingest_queue_.reorder_counters();
}

void DdsReplayServer::CommitQueued() {
  const IngestCommit commit = ingest_queue_.Commit();
  if (commit.error) {
    spdlog::error(
        "{} batches (the first: {} of actor {}) not stored (the actors send them again): {}",
        commit.batches, commit.first_sequence, commit.first_actor, *commit.error);
  }
  for (const auto& [actor, sequence] : commit.acknowledged) PublishWatermark(actor, sequence);
}

void DdsReplayServer::ImaginedLoop() {
  while (!stop_) {
    if (!endpoints_->imagined.WaitForData(kPoll)) continue;
    const dds::Loan<wire::ImaginedBatch> loan = endpoints_->imagined.TakeLoan(4);
    for (std::size_t i = 0; i < loan.size() && !stop_; ++i) {
      if (loan.valid(i)) HandleImagined(loan[i]);
    }
  }
}

void DdsReplayServer::HandleImagined(const wire::ImaginedBatch& batch) {
  const char* source = batch.source ? batch.source : "";
  std::vector<ImaginedItem> items;
  items.reserve(batch.items._length);
  std::map<std::string, uint64_t> dropped;
  std::string first_reason;
  for (uint32_t i = 0; i < batch.items._length; ++i) {
    const wire::ImaginedTransition& in = batch.items._buffer[i];
    const std::string_view data(reinterpret_cast<const char*>(in.data._buffer), in.data._length);
    std::string reason;
    try {
      DecodeImagined(shape_, data);
      if (options_.known_policy_version && !options_.known_policy_version(in.policy_version)) {
        reason = "policy_version: item " + std::to_string(i) + " has unknown policy version " +
                 std::to_string(in.policy_version);
      }
    } catch (const ImaginedCodecError& e) {
      reason = e.what();
    }
    if (!reason.empty()) {
      ++dropped[dds::ReasonKind(reason)];
      if (first_reason.empty()) first_reason = "item " + std::to_string(i) + ": " + reason;
      continue;
    }
    items.push_back(ImaginedItem{std::string(data), in.model_version, in.policy_version});
  }
  if (!first_reason.empty()) {
    spdlog::warn("dropped {} of {} imagined items of batch {} from '{}'; first: {}",
                 batch.items._length - items.size(), batch.items._length, batch.sequence_number,
                 source, first_reason);
  }
  const std::size_t good = items.size();
  const WaitStatus wait = service_->InsertImagined(std::move(items));
  common::MutexLock lock(mu_);
  ++counters_.imagined_batches_received;
  for (const auto& [kind, n] : dropped) counters_.dropped_imagined[kind] += n;
  if (wait == WaitStatus::kOk) counters_.imagined_stored += good;
}

void DdsReplayServer::PublishWatermark(uint32_t actor, uint64_t sequence) {
  wire::Watermark mark{};
  mark.actor = actor;
  mark.sequence_number = sequence;
  try {
    endpoints_->watermarks.Write(mark);
    common::MutexLock lock(mu_);
    ++counters_.watermarks_published;
  } catch (const dds::DdsError& e) {
    spdlog::warn("watermark {} of actor {} not published: {}", sequence, actor, e.what());
  }
}

void DdsReplayServer::RequestLoop() {
  dds::Samples<wire::SampleRequest> taken(64);
  std::vector<std::size_t> order;
  while (!stop_) {
    RetryParked();
    const bool data = endpoints_->requests.WaitForData(parked_.empty() ? kPoll : kParkedPoll);
    if (!data) continue;
    const std::size_t n = endpoints_->requests.Take(taken);
    // A take groups samples by instance (one per request); the writers' timestamps restore the
    // order each client sent them in.
    order.resize(n);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const auto ta = taken.info(a).source_timestamp;
      const auto tb = taken.info(b).source_timestamp;
      if (ta != tb) return ta < tb;
      return taken[a].header.correlation_id < taken[b].header.correlation_id;
    });
    const auto now = std::chrono::steady_clock::now();
    for (const std::size_t i : order) {
      if (stop_) break;
      if (!taken.valid(i)) continue;
      const wire::SampleRequest& r = taken[i];
      ParkedRequest request;
      request.client = r.header.client_id ? r.header.client_id : "";
      request.table = r.table ? r.table : "";
      request.batch_size = r.batch_size;
      request.correlation_id = r.header.correlation_id;
      request.pacing = r.unpaced ? Pacing::kUnpaced : Pacing::kPaced;
      request.deadline = now + options_.sample_timeout;
      if (!TryServe(request)) parked_.push_back(std::move(request));
    }
  }
}

void DdsReplayServer::RetryParked() {
  for (auto it = parked_.begin(); it != parked_.end() && !stop_;) {
    it = TryServe(*it) ? parked_.erase(it) : std::next(it);
  }
}

bool DdsReplayServer::TryServe(const ParkedRequest& request) {
  // A new client's reply writer has not matched its reader yet: the request waits parked (no
  // thread blocks, no sample is drawn for a reply that would be lost) up to reply_match_timeout.
  const ReplyWriter& writer = ReplyWriterFor(request.client);
  if (writer.writer->MatchedReaders() == 0 && !stop_ &&
      std::chrono::steady_clock::now() < writer.created + options_.reply_match_timeout) {
    return false;
  }
  const bool model = request.table == kModelTable;
  const uint32_t max_batch = model ? static_cast<uint32_t>(std::max<std::size_t>(
                                         1, kMaxImaginedReplyBytes / EncodedImaginedSize(shape_)))
                                   : kMaxBatchSize;
  std::string error;
  SampleResult result;
  if (!model && request.table != kEnvTable) {
    error = "unknown table '" + request.table + "'; the tables are 'env' and 'model'";
  } else if (request.batch_size > max_batch) {
    error = "batch_size " + std::to_string(request.batch_size) + " is above the limit " +
            std::to_string(max_batch) + " of table '" + request.table + "'; send several requests";
  } else {
    try {
      result = service_->Sample(request.table, request.batch_size, rng_,
                                std::chrono::nanoseconds::zero(), request.pacing);
      if (result.wait == WaitStatus::kTimeout) {
        if (std::chrono::steady_clock::now() < request.deadline && !stop_) return false;
        error = "rate limiter timeout: table '" + request.table + "' could not give " +
                std::to_string(request.batch_size) + " samples within " +
                std::to_string(
                    std::chrono::duration_cast<milliseconds>(options_.sample_timeout).count()) +
                " ms (too few items or too many samples per insert); ask again";
      } else if (result.wait == WaitStatus::kCancelled) {
        error = "the replay is stopping";
      }
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  Reply(request, result, error);
  return true;
}

void DdsReplayServer::Reply(const ParkedRequest& request, const SampleResult& result,
                            const std::string& error) {
  const std::string& client = request.client;
  // Scans and imagined bytes are borrowed from `result`, which outlives the write.
  std::vector<std::vector<wire::ScanFrame>> frames;
  std::vector<wire::SampledTransition> items;
  std::vector<wire::ImaginedTransition> imagined;
  for (const SampledItem& item : result.items) {
    if (const auto* t = std::get_if<TransitionSample>(&item)) {
      frames.emplace_back();
      items.emplace_back();
      BorrowToWire(*t, &frames.back(), &items.back());
    } else {
      const ImaginedItem& m = std::get<ImaginedItem>(item);
      wire::ImaginedTransition& out = imagined.emplace_back();
      dds::BorrowSequence(&out.data, const_cast<char*>(m.data.data()), m.data.size());
      out.model_version = m.model_version;
      out.policy_version = m.policy_version;
    }
  }
  wire::SampleReply reply{};
  reply.header.client_id = CString(client);
  reply.header.correlation_id = request.correlation_id;
  dds::BorrowSequence(&reply.items, items.data(), items.size());
  reply.error = CString(error);
  dds::BorrowSequence(&reply.imagined, imagined.data(), imagined.size());
  reply.env_inserts = service_->EnvInserts();

  try {
    ReplyWriter& writer = ReplyWriterFor(client);
    if (writer.writer->MatchedReaders() == 0) {
      spdlog::warn(
          "no reader of client '{}' matched its reply writer within {} ms; reply {} may "
          "be lost",
          client, std::chrono::duration_cast<milliseconds>(options_.reply_match_timeout).count(),
          request.correlation_id);
    }
    writer.last_used = ++endpoints_->replies_written;
    writer.writer->Write(reply);
  } catch (const dds::DdsError& e) {
    spdlog::warn("reply {} to client '{}' not sent: {}", request.correlation_id, client, e.what());
  }
  common::MutexLock lock(mu_);
  ++counters_.requests;
  if (!error.empty()) ++counters_.request_errors;
  counters_.items_sent += items.size();
  counters_.imagined_sent += imagined.size();
}

DdsReplayServer::ReplyWriter& DdsReplayServer::ReplyWriterFor(const std::string& client) {
  auto& writers = endpoints_->replies;
  const auto found = writers.find(client);
  if (found != writers.end()) return found->second;
  if (writers.size() >= kMaxReplyWriters) {
    const auto oldest = std::min_element(writers.begin(), writers.end(), [](auto& a, auto& b) {
      return a.second.last_used < b.second.last_used;
    });
    spdlog::info(
        "dropping the reply writer of client '{}' ({} clients, the least recently "
        "served goes)",
        oldest->first, writers.size());
    writers.erase(oldest);
  }
  ReplyWriter& made = writers[client];
  made.writer = std::make_unique<dds::Writer<wire::SampleReply>>(
      participant_, endpoints_->replies_topic,
      dds::qos::RequestReply(dds::qos::ClientPartition(client)));
  made.created = std::chrono::steady_clock::now();
  made.last_used = endpoints_->replies_written;
  return made;
}

void DdsReplayServer::StatsLoop() {
  auto next = std::chrono::steady_clock::now() + options_.stats_period;
  while (!stop_) {
    if (std::chrono::steady_clock::now() < next) {
      std::this_thread::sleep_for(
          std::min<std::chrono::nanoseconds>(kPoll, next - std::chrono::steady_clock::now()));
      continue;
    }
    next += options_.stats_period;
    PublishStats();
  }
}

std::vector<std::pair<std::string, double>> DdsReplayServer::StatValues() {
  namespace s = replay_stats;
  const ServiceCounters c = service_->Counters();
  const DdsReplayServerCounters d = counters();
  double inserts_per_s = 0.0;
  double model_inserts_per_s = 0.0;
  double samples_per_s = 0.0;
  {
    common::MutexLock lock(rate_mu_);
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - last_time_).count();
    const uint64_t samples = c.env.samples + c.model.samples;
    if (dt > 0.0) {
      inserts_per_s = static_cast<double>(c.env.inserts - last_inserts_) / dt;
      model_inserts_per_s = static_cast<double>(c.model.inserts - last_model_inserts_) / dt;
      samples_per_s = static_cast<double>(samples - last_samples_) / dt;
    }
    last_time_ = now;
    last_inserts_ = c.env.inserts;
    last_model_inserts_ = c.model.inserts;
    last_samples_ = samples;
  }
  std::vector<std::pair<std::string, double>> v = {
      {s::kInsertsPerS, inserts_per_s},
      {s::kModelInsertsPerS, model_inserts_per_s},
      {s::kSamplesPerS, samples_per_s},
      {s::kEnvItems, static_cast<double>(c.env.items)},
      {s::kEnvBytes, static_cast<double>(c.env.bytes)},
      {s::kModelItems, static_cast<double>(c.model.items)},
      {s::kModelBytes, static_cast<double>(c.model.bytes)},
      {s::kBatches, static_cast<double>(c.batches)},
      {s::kDuplicates, static_cast<double>(c.duplicate_batches)},
      {s::kWatermarks, static_cast<double>(c.watermarks.size())},
      {s::kRequests, static_cast<double>(d.requests)},
      {s::kRequestErrors, static_cast<double>(d.request_errors)},
      {s::kRecoveredRecords, static_cast<double>(c.recovery.records)},
      {s::kRecoveredSegments, static_cast<double>(c.recovery.segments)},
      {s::kTornTailBytes, static_cast<double>(c.recovery.torn_tail_bytes)},
      {s::kCorruptRecords, static_cast<double>(c.recovery.corrupt_records)},
      {s::kImaginedBatches, static_cast<double>(d.imagined_batches_received)},
      {s::kReorderHeld, static_cast<double>(d.reorder.held)},
      {s::kReorderOverflow, static_cast<double>(d.reorder.overflow)},
  };
  uint64_t dropped = 0;
  for (const auto& [kind, count] : d.dropped) {
    v.emplace_back(s::kDroppedPrefix + kind, static_cast<double>(count));
    dropped += count;
  }
  v.emplace_back(std::string(s::kDroppedPrefix) + "total", static_cast<double>(dropped));
  uint64_t dropped_imagined = 0;
  for (const auto& [kind, count] : d.dropped_imagined) {
    v.emplace_back(std::string(s::kDroppedImagined) + "_" + kind, static_cast<double>(count));
    dropped_imagined += count;
  }
  v.emplace_back(s::kDroppedImagined, static_cast<double>(dropped_imagined));
  return v;
}

void DdsReplayServer::PublishStats() { endpoints_->stats.Publish(StatValues()); }

}  // namespace socnav::replay
