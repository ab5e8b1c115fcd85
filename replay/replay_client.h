#pragma once
// The client side of socnav-replay for the learner and the modelserver (DESIGN.md §3): sample
// requests in the client's own partition with several in flight, replies matched to them by
// correlation id, and imagined transitions sent to the "model" table. DDS inside; what comes out
// is DDS-free (TransitionSample, ImaginedItem).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/participant.h"
#include "idl/config.pb.h"
#include "replay/model_table.h"
#include "replay/sample.h"
#include "replay/sample_batch.h"

namespace socnav::replay {

struct ReplayClientOptions {
  // How long a new request writer waits to match the replay's reader before sending anyway.
  std::chrono::nanoseconds match_timeout = std::chrono::seconds(5);
  // How long InsertImagined keeps retrying one sample the replay holds back (back-pressure)
  // before it throws common::dds::DdsError with code() DDS_RETCODE_TIMEOUT.
  std::chrono::nanoseconds insert_timeout = std::chrono::seconds(60);
  // Whether this client's "env" samples skip the rate limiter's samples-per-insert ratio and do
  // not count in it (ReplayService Pacing::kUnpaced): true for the model server, whose training
  // data and rollout starts are not policy updates; false for the learner.
  bool unpaced = false;
  // Whether this client writes imagined items (InsertImagined): only then does it create the
  // imagined writer (under DDS Security only the model server's role may have one).
  bool inserts_imagined = false;
  // How long a request may stay unanswered while the replay is matched before it no longer
  // counts as in flight (SampleStream then asks again): a reply lost on the way would otherwise
  // hold its slot for ever. The replay answers within its sample timeout (1 s), errors included.
  std::chrono::nanoseconds reply_timeout = std::chrono::seconds(60);
};

class ReplayClient {
 public:
  // A client named `client_id` (unique among the replay's clients; it names the partition) on
  // `participant`, which must outlive this. Throws common::dds::DdsError.
  ReplayClient(const config::Config& cfg, const common::dds::Participant& participant,
               const std::string& client_id, ReplayClientOptions options = {});
  ~ReplayClient();
  ReplayClient(const ReplayClient&) = delete;
  ReplayClient& operator=(const ReplayClient&) = delete;

  // Sends a request for `batch_size` items of `table`; returns its correlation id. Without a
  // matched replay after match_timeout nothing is sent (and nothing counts as in flight). Throws
  // common::dds::DdsError.
  uint64_t Request(const std::string& table, uint32_t batch_size);

  // The next reply to one of this client's requests for `table`, in arrival order, waiting up to
  // `timeout`; nullopt when none came. Replies for other tables are kept for their callers;
  // replies to requests not in flight (e.g. of a previous client of the same id) are dropped. A
  // reply that fails ValidateSampleBatch for this config comes back with no items and `error`
  // "malformed reply: <why>" (counted by malformed_replies), so nothing downstream reads it.
  std::optional<SampleBatch> NextReply(const std::string& table, std::chrono::nanoseconds timeout);

  // Requests for `table` sent and not yet answered.
  std::size_t in_flight(const std::string& table) const;

  // Requests for `table` whose replies have not been taken by NextReply: in flight, or answered
  // and waiting in its queue.
  std::size_t outstanding(const std::string& table) const;

  // Sends imagined items to the "model" table in samples of at most `items_per_sample`
  // (reliable; blocks while the replay applies back-pressure). Throws common::dds::DdsError, or
  // std::invalid_argument (before sending anything) on items_per_sample 0 or an item whose size
  // is not EncodedImaginedSize of the config's map, std::logic_error without
  // ReplayClientOptions::inserts_imagined.
  void InsertImagined(const std::vector<ImaginedItem>& items, std::size_t items_per_sample);

  // Whether a replay is matched on the request topic now.
  bool connected() const;

  // Replies refused by ValidateSampleBatch since construction.
  uint64_t malformed_replies() const;

 private:
  struct Endpoints;
  std::unique_ptr<Endpoints> endpoints_;
};

// Keeps `depth` requests of one (table, batch_size) outstanding on `client` (in flight or
// answered and not yet taken; ReplayClient::outstanding) and hands out the replies in arrival
// order, sending a new request for each one taken: so a consumer that trains while the replay
// samples never waits for a round trip, and never has more than `depth` replies in memory. The
// stream should be the only taker of `table`'s replies on its client.
class SampleStream {
 public:
  // `client` must outlive this; sends the first `depth` requests now.
  SampleStream(ReplayClient* client, std::string table, uint32_t batch_size, uint32_t depth);

  // The next reply (successful or not), waiting up to `timeout`; nullopt when none came.
  std::optional<SampleBatch> Next(std::chrono::nanoseconds timeout);

 private:
  ReplayClient* client_;
  std::string table_;
  uint32_t batch_size_;
  uint32_t depth_;
};

}  // namespace socnav::replay
