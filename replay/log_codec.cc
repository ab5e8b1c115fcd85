#include "replay/log_codec.h"

#include <cstring>
#include <string>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "log_codec writes host byte order and assumes a little-endian host"
#endif

namespace socnav::replay {
namespace {

constexpr uint8_t kVersion = 1;
constexpr std::size_t kBatchHeaderBytes = 18;
constexpr std::size_t kRecordFixedBytes = 75;  // a record without its scan readings

template <typename T>
void Put(std::string* out, const T& value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <typename T, std::size_t N>
void PutArray(std::string* out, const std::array<T, N>& values) {
  out->append(reinterpret_cast<const char*>(values.data()), sizeof(T) * N);
}

// Bounds-checked little-endian reader over one payload.
class Reader {
 public:
  explicit Reader(std::string_view data) : data_(data) {}

  template <typename T>
  T Get(const char* field) {
    T value;
    Copy(&value, sizeof(T), field);
    return value;
  }

  template <typename T, std::size_t N>
  void GetArray(std::array<T, N>* values, const char* field) {
    Copy(values->data(), sizeof(T) * N, field);
  }

  void Copy(void* dst, std::size_t bytes, const char* field) {
    if (data_.size() - pos_ < bytes) {
      throw CodecError("replay payload ends inside " + std::string(field) + " at byte " +
                       std::to_string(pos_) + " of " + std::to_string(data_.size()));
    }
    if (bytes == 0) return;  // dst may be an empty vector's null data()
    std::memcpy(dst, data_.data() + pos_, bytes);
    pos_ += bytes;
  }

  void ExpectEnd() const {
    if (pos_ != data_.size()) {
      throw CodecError("replay payload has " + std::to_string(data_.size() - pos_) +
                       " unexpected trailing bytes");
    }
  }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
};

void ExpectHeader(Reader* in, PayloadKind kind) {
  const auto got = in->Get<uint8_t>("kind");
  if (got != static_cast<uint8_t>(kind)) {
    throw CodecError("replay payload kind " + std::to_string(got) + ", expected " +
                     std::to_string(static_cast<int>(kind)));
  }
  const auto version = in->Get<uint8_t>("version");
  if (version != kVersion) {
    throw CodecError("replay payload format version " + std::to_string(version) +
                     " is not supported (this build reads version " + std::to_string(kVersion) +
                     ")");
  }
}

void PutRecord(std::string* out, const common::StepRecord& r) {
  if (r.scan_mm.size() > UINT16_MAX) {
    throw CodecError("StepRecord scan has " + std::to_string(r.scan_mm.size()) +
                     " readings; the log format holds at most 65535");
  }
  Put(out, r.actor);
  Put(out, r.world);
  Put(out, r.agent);
  Put(out, r.episode);
  Put(out, r.step);
  Put(out, static_cast<uint16_t>(r.scan_mm.size()));
  out->append(reinterpret_cast<const char*>(r.scan_mm.data()), r.scan_mm.size() * 2);
  PutArray(out, r.pose);
  PutArray(out, r.velocity);
  PutArray(out, r.goal_local);
  PutArray(out, r.action);
  Put(out, r.reward);
  Put(out, static_cast<uint8_t>((r.terminal ? 1 : 0) | (r.truncated ? 2 : 0)));
  Put(out, r.policy_version);
}

common::StepRecord GetRecord(Reader* in) {
  common::StepRecord r;
  r.actor = in->Get<uint32_t>("actor");
  r.world = in->Get<uint32_t>("world");
  r.agent = in->Get<uint32_t>("agent");
  r.episode = in->Get<uint64_t>("episode");
  r.step = in->Get<uint32_t>("step");
  r.scan_mm.resize(in->Get<uint16_t>("beams"));
  in->Copy(r.scan_mm.data(), r.scan_mm.size() * 2, "scan_mm");
  in->GetArray(&r.pose, "pose");
  in->GetArray(&r.velocity, "velocity");
  in->GetArray(&r.goal_local, "goal_local");
  in->GetArray(&r.action, "action");
  r.reward = in->Get<float>("reward");
  const auto flags = in->Get<uint8_t>("flags");
  if (flags > 3) throw CodecError("StepRecord flags " + std::to_string(flags) + " are not 0..3");
  r.terminal = (flags & 1) != 0;
  r.truncated = (flags & 2) != 0;
  r.policy_version = in->Get<uint64_t>("policy_version");
  return r;
}

}  // namespace

std::string EncodeStepBatch(uint32_t actor, uint64_t sequence,
                            const std::vector<common::StepRecord>& records) {
  std::string out;
  std::size_t bytes = kBatchHeaderBytes;
  for (const common::StepRecord& r : records) bytes += kRecordFixedBytes + 2 * r.scan_mm.size();
  out.reserve(bytes);
  Put(&out, static_cast<uint8_t>(PayloadKind::kStepBatch));
  Put(&out, kVersion);
  Put(&out, actor);
  Put(&out, sequence);
  Put(&out, static_cast<uint32_t>(records.size()));
  for (const common::StepRecord& r : records) PutRecord(&out, r);
  return out;
}

std::string EncodeWatermarks(const Watermarks& watermarks) {
  std::string out;
  Put(&out, static_cast<uint8_t>(PayloadKind::kWatermarks));
  Put(&out, kVersion);
  Put(&out, static_cast<uint32_t>(watermarks.size()));
  for (const auto& [actor, sequence] : watermarks) {
    Put(&out, actor);
    Put(&out, sequence);
  }
  return out;
}

PayloadKind PeekPayloadKind(std::string_view payload) {
  if (payload.empty()) throw CodecError("replay payload is empty");
  const auto kind = static_cast<uint8_t>(payload[0]);
  if (kind != static_cast<uint8_t>(PayloadKind::kStepBatch) &&
      kind != static_cast<uint8_t>(PayloadKind::kWatermarks)) {
    throw CodecError("replay payload kind " + std::to_string(kind) + " is unknown");
  }
  Reader in(payload);
  ExpectHeader(&in, static_cast<PayloadKind>(kind));
  return static_cast<PayloadKind>(kind);
}

StepBatch DecodeStepBatch(std::string_view payload) {
  Reader in(payload);
  ExpectHeader(&in, PayloadKind::kStepBatch);
  StepBatch batch;
  batch.actor = in.Get<uint32_t>("batch actor");
  batch.sequence = in.Get<uint64_t>("sequence");
  const auto count = in.Get<uint32_t>("count");
  if (count > payload.size()) {
    throw CodecError("replay payload claims " + std::to_string(count) + " records in " +
                     std::to_string(payload.size()) + " bytes");
  }
  batch.records.reserve(count);
  for (uint32_t i = 0; i < count; ++i) batch.records.push_back(GetRecord(&in));
  in.ExpectEnd();
  return batch;
}

Watermarks DecodeWatermarks(std::string_view payload) {
  Reader in(payload);
  ExpectHeader(&in, PayloadKind::kWatermarks);
  const auto count = in.Get<uint32_t>("count");
  Watermarks out;
  for (uint32_t i = 0; i < count; ++i) {
    const auto actor = in.Get<uint32_t>("watermark actor");
    out[actor] = in.Get<uint64_t>("watermark sequence");
  }
  in.ExpectEnd();
  return out;
}

}  // namespace socnav::replay
