#include "replay/replay_client.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <stdexcept>
#include <thread>
#include <utility>

#include "common/dds/dds_error.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/sequence.h"
#include "common/dds/topic.h"
#include "common/dds/writer.h"
#include "common/thread_annotations.h"
#include "replay/imagined_codec.h"
#include "replay/sample_wire.h"

namespace socnav::replay {
namespace {

namespace dds = common::dds;

// How long the receiver waits for a reply before it looks at the stop flag again.
constexpr std::chrono::milliseconds kPoll{100};
// A malformed reply is logged the first time and then once per this many.
constexpr uint64_t kMalformedWarnEvery = 100;

char* CString(const std::string& s) { return const_cast<char*>(s.c_str()); }

// A first correlation id unlikely to be in flight for an earlier client of the same id: the
// wall clock in nanoseconds, which grows from one process start to the next.
uint64_t FirstCorrelationId() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

}  // namespace

struct ReplayClient::Endpoints {
  Endpoints(const config::Config& cfg, const dds::Participant& p, const std::string& id,
            const ReplayClientOptions& opts)
      : client_id(id),
        options(opts),
        shape{cfg.map().frames(), cfg.map().rows(), cfg.map().cols()},
        limits{cfg.laser().beams(), cfg.map().frames(), shape},
        requests_topic(p),
        replies_topic(p),
        requests(p, requests_topic, dds::qos::RequestReply(dds::qos::ClientPartition(id))),
        replies(p, replies_topic, dds::qos::RequestReply(dds::qos::ClientPartition(id))),
        next_correlation(FirstCorrelationId()) {
    if (!opts.inserts_imagined) return;
    imagined_topic = std::make_unique<dds::Topic<wire::ImaginedBatch>>(p);
    imagined = std::make_unique<dds::Writer<wire::ImaginedBatch>>(p, *imagined_topic,
                                                                  dds::qos::Imagined());
  }

  // Takes replies until stopped: each one to a request in flight goes to its table's queue.
  void ReceiveLoop() {
    while (!stop) {
      ForgetLostRequests();
      if (!replies.WaitForData(kPoll)) continue;
      const dds::Loan<wire::SampleReply> loan = replies.TakeLoan(16);
      for (std::size_t i = 0; i < loan.size(); ++i) {
        if (loan.valid(i)) Deliver(loan[i]);
      }
    }
  }

  // A replay that went away will not answer what it was asked: while none is matched, nothing
  // is in flight (SampleStream asks again once one is). Nor will one whose reply was lost: a
  // request unanswered for options.reply_timeout is forgotten too (a late reply is dropped).
  void ForgetLostRequests() SOCNAV_EXCLUDES(mu) {
    const bool matched = requests.MatchedReaders() > 0;
    common::MutexLock lock(mu);
    if (in_flight.empty()) return;
    if (!matched) {
      spdlog::warn("replay client '{}': the replay went away; {} requests in flight are lost",
                   client_id, in_flight.size());
      in_flight.clear();
      return;
    }
    const auto now = std::chrono::steady_clock::now();
    std::size_t expired = 0;
    for (auto it = in_flight.begin(); it != in_flight.end();) {
      if (now - it->second.sent < options.reply_timeout) {
        ++it;
        continue;
      }
      it = in_flight.erase(it);
      ++expired;
    }
    if (expired > 0) {
      spdlog::warn(
          "replay client '{}': {} requests unanswered after {} ms are no longer in flight",
          client_id, expired,
          std::chrono::duration_cast<std::chrono::milliseconds>(options.reply_timeout).count());
    }
  }

  // The request stays in flight until its reply is queued, so that in flight plus queued never
  // reads one short while the reply is converted.
  void Deliver(const wire::SampleReply& reply) SOCNAV_EXCLUDES(mu) {
    const uint64_t id = reply.header.correlation_id;
    std::string table;
    {
      common::MutexLock lock(mu);
      const auto it = in_flight.find(id);
      if (it == in_flight.end()) return;
      table = it->second.table;
    }
    SampleBatch batch = SampleBatchFromWire(reply, table);
    if (const std::optional<std::string> reason = ValidateSampleBatch(batch, limits)) {
      const uint64_t count = ++malformed;
      if (count == 1 || count % kMalformedWarnEvery == 0) {
        spdlog::warn("replay client '{}': malformed reply {} ({} so far), dropped: {}", client_id,
                     id, count, *reason);
      }
      batch.transitions.clear();
      batch.imagined.clear();
      batch.error = "malformed reply: " + *reason;
    }
    common::MutexLock lock(mu);
    in_flight.erase(id);
    ready[table].push_back(std::move(batch));
    cv.notify_all();
  }

  // Requests for `table` in flight.
  std::size_t InFlightLocked(const std::string& table) const SOCNAV_REQUIRES(mu) {
    return static_cast<std::size_t>(
        std::count_if(in_flight.begin(), in_flight.end(),
                      [&](const auto& entry) { return entry.second.table == table; }));
  }

  std::string client_id;
  ReplayClientOptions options;
  StackShape shape;
  SampleLimits limits;
  dds::Topic<wire::SampleRequest> requests_topic;
  dds::Topic<wire::SampleReply> replies_topic;
  dds::Writer<wire::SampleRequest> requests;
  dds::Reader<wire::SampleReply> replies;
  // With ReplayClientOptions::inserts_imagined only.
  std::unique_ptr<dds::Topic<wire::ImaginedBatch>> imagined_topic;
  std::unique_ptr<dds::Writer<wire::ImaginedBatch>> imagined;

  mutable common::Mutex mu;
  std::condition_variable cv;
  uint64_t next_correlation SOCNAV_GUARDED_BY(mu);
  // A request sent and not yet answered.
  struct InFlight {
    std::string table;
    std::chrono::steady_clock::time_point sent;
  };
  std::map<uint64_t, InFlight> in_flight SOCNAV_GUARDED_BY(mu);  // by correlation id
  // Replies not yet handed out.
  std::map<std::string, std::deque<SampleBatch>> ready SOCNAV_GUARDED_BY(mu);

  common::Mutex insert_mu;  // serializes InsertImagined
  uint64_t imagined_sequence SOCNAV_GUARDED_BY(insert_mu) = 0;

  std::atomic<uint64_t> malformed{0};
  std::atomic<bool> stop{false};
  std::thread receiver;
};

ReplayClient::ReplayClient(const config::Config& cfg, const common::dds::Participant& participant,
                           const std::string& client_id, ReplayClientOptions options)
    : endpoints_(std::make_unique<Endpoints>(cfg, participant, client_id, options)) {
  endpoints_->receiver = std::thread([e = endpoints_.get()] { e->ReceiveLoop(); });
}

ReplayClient::~ReplayClient() {
  endpoints_->stop = true;
  endpoints_->receiver.join();
}

uint64_t ReplayClient::Request(const std::string& table, uint32_t batch_size) {
  Endpoints& e = *endpoints_;
  if (!connected() && !e.requests.WaitForMatch(1, e.options.match_timeout)) {
    spdlog::warn(
        "replay client '{}': no replay matched within {} ms; request for '{}' not sent",
        e.client_id,
        std::chrono::duration_cast<std::chrono::milliseconds>(e.options.match_timeout).count(),
        table);
    common::MutexLock lock(e.mu);
    return e.next_correlation++;
  }
  uint64_t id = 0;
  {
    common::MutexLock lock(e.mu);
    id = e.next_correlation++;
    e.in_flight.emplace(id, Endpoints::InFlight{table, std::chrono::steady_clock::now()});
  }
  wire::SampleRequest request{};
  request.header.client_id = CString(e.client_id);
  request.header.correlation_id = id;
  request.table = CString(table);
  request.batch_size = batch_size;
  request.unpaced = e.options.unpaced;
  try {
    e.requests.Write(request);
  } catch (const dds::DdsError&) {
    common::MutexLock lock(e.mu);
    e.in_flight.erase(id);
    throw;
  }
  return id;
}

std::optional<SampleBatch> ReplayClient::NextReply(const std::string& table,
                                                   std::chrono::nanoseconds timeout) {
  Endpoints& e = *endpoints_;
  // Capped so that steady_clock::now() + timeout cannot overflow.
  const auto wait = std::min<std::chrono::nanoseconds>(timeout, std::chrono::hours(24 * 365));
  common::MutexLock lock(e.mu);
  std::deque<SampleBatch>& queue = e.ready[table];
  if (!lock.WaitFor(e.cv, wait, [&] { return !queue.empty(); })) return std::nullopt;
  SampleBatch batch = std::move(queue.front());
  queue.pop_front();
  return batch;
}

std::size_t ReplayClient::in_flight(const std::string& table) const {
  common::MutexLock lock(endpoints_->mu);
  return endpoints_->InFlightLocked(table);
}

std::size_t ReplayClient::outstanding(const std::string& table) const {
  common::MutexLock lock(endpoints_->mu);
  const auto queued = endpoints_->ready.find(table);
  return endpoints_->InFlightLocked(table) +
         (queued == endpoints_->ready.end() ? 0 : queued->second.size());
}

void ReplayClient::InsertImagined(const std::vector<ImaginedItem>& items,
                                  std::size_t items_per_sample) {
  Endpoints& e = *endpoints_;
  if (!e.imagined) {
    throw std::logic_error("ReplayClient::InsertImagined: client '" + e.client_id +
                           "' was made without ReplayClientOptions::inserts_imagined");
  }
  if (items_per_sample == 0) {
    throw std::invalid_argument("ReplayClient::InsertImagined: items_per_sample must be >= 1");
  }
  const std::size_t size = EncodedImaginedSize(e.shape);
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].data.size() != size) {
      throw std::invalid_argument("ReplayClient::InsertImagined: item " + std::to_string(i) +
                                  " has " + std::to_string(items[i].data.size()) +
                                  " bytes; EncodeImagined makes " + std::to_string(size) +
                                  " for this config's map; nothing was sent");
    }
  }
  if (items.empty()) return;
  common::MutexLock lock(e.insert_mu);
  if (e.imagined->MatchedReaders() == 0 && !e.imagined->WaitForMatch(1, e.options.match_timeout)) {
    spdlog::warn("replay client '{}': no replay matched its imagined writer; {} items are lost",
                 e.client_id, items.size());
  }
  std::vector<wire::ImaginedTransition> wire_items;
  for (std::size_t begin = 0; begin < items.size(); begin += items_per_sample) {
    const std::size_t end = std::min(items.size(), begin + items_per_sample);
    wire_items.assign(end - begin, wire::ImaginedTransition{});
    for (std::size_t i = begin; i < end; ++i) {
      wire::ImaginedTransition& out = wire_items[i - begin];
      dds::BorrowSequence(&out.data, const_cast<char*>(items[i].data.data()), items[i].data.size());
      out.model_version = items[i].model_version;
      out.policy_version = items[i].policy_version;
    }
    wire::ImaginedBatch batch{};
    batch.source = CString(e.client_id);
    batch.sequence_number = ++e.imagined_sequence;
    dds::BorrowSequence(&batch.items, wire_items);
    const auto deadline = std::chrono::steady_clock::now() + e.options.insert_timeout;
    for (;;) {
      try {
        e.imagined->Write(batch);
        break;
      } catch (const dds::DdsError& err) {
        if (err.code() != DDS_RETCODE_TIMEOUT || std::chrono::steady_clock::now() >= deadline) {
          throw;
        }
      }
    }
  }
}

bool ReplayClient::connected() const { return endpoints_->requests.MatchedReaders() > 0; }

uint64_t ReplayClient::malformed_replies() const { return endpoints_->malformed.load(); }

SampleStream::SampleStream(ReplayClient* client, std::string table, uint32_t batch_size,
                           uint32_t depth)
    : client_(client), table_(std::move(table)), batch_size_(batch_size), depth_(depth) {
  for (uint32_t i = 0; i < depth_ && (i == 0 || client_->connected()); ++i) {
    client_->Request(table_, batch_size_);
  }
}

std::optional<SampleBatch> SampleStream::Next(std::chrono::nanoseconds timeout) {
  std::optional<SampleBatch> batch = client_->NextReply(table_, timeout);
  // One new request per reply taken: replies that arrived and wait to be taken count towards
  // the depth like those still on their way. Requests lost with a replay that went away, or sent
  // before one matched, are replaced once one is there.
  if (client_->connected()) {
    while (client_->outstanding(table_) < depth_) client_->Request(table_, batch_size_);
  }
  return batch;
}

}  // namespace socnav::replay
