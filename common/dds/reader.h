#pragma once
// A reader of wire type T: wait for data, take with a loan or into reusable samples.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common/dds/matching.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader_core.h"
#include "common/dds/topic.h"

namespace socnav::common::dds {

template <class T>
class Reader;

// Samples lent by the reader; returned to it when this goes (before the Reader does).
template <class T>
class Loan {
 public:
  ~Loan() {
    if (size_ > 0) dds_return_loan(reader_, buf_.data(), static_cast<int32_t>(size_));
  }
  Loan(Loan&& other) noexcept
      : reader_(other.reader_),
        buf_(std::move(other.buf_)),
        infos_(std::move(other.infos_)),
        size_(other.size_) {
    other.size_ = 0;
  }
  Loan& operator=(Loan&&) = delete;
  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;

  // The number of samples taken, valid or not.
  std::size_t size() const { return size_; }
  // Sample `i`; only its key fields are meaningful unless valid(i).
  const T& operator[](std::size_t i) const { return *static_cast<const T*>(buf_[i]); }
  const dds_sample_info_t& info(std::size_t i) const { return infos_[i]; }
  // Whether sample `i` carries data (false: a dispose or unregister notice).
  bool valid(std::size_t i) const { return infos_[i].valid_data; }

 private:
  friend class Reader<T>;
  Loan(dds_entity_t reader, uint32_t max) : reader_(reader), buf_(max, nullptr), infos_(max) {}
  void** buffers() { return buf_.data(); }
  dds_sample_info_t* infos() { return infos_.data(); }
  void set_size(std::size_t n) { size_ = n; }

  dds_entity_t reader_;
  std::vector<void*> buf_;
  std::vector<dds_sample_info_t> infos_;
  std::size_t size_ = 0;
};

// Caller-owned samples a take deserializes into; sequence and string storage is kept and reused
// by the next take, and freed with this object.
template <class T>
class Samples {
 public:
  // Room for `capacity` samples per take.
  explicit Samples(std::size_t capacity) : samples_(capacity), buf_(capacity), infos_(capacity) {
    for (std::size_t i = 0; i < capacity; ++i) buf_[i] = &samples_[i];
  }
  ~Samples() {
    for (T& s : samples_) dds_sample_free(&s, TopicTraits<T>::Descriptor(), DDS_FREE_CONTENTS);
  }
  Samples(Samples&&) noexcept = default;
  Samples& operator=(Samples&&) = delete;
  Samples(const Samples&) = delete;
  Samples& operator=(const Samples&) = delete;

  std::size_t capacity() const { return samples_.size(); }
  // Exchanges the samples (and their storage) of this and `other`.
  void Swap(Samples& other) noexcept {
    samples_.swap(other.samples_);
    buf_.swap(other.buf_);
    infos_.swap(other.infos_);
    std::swap(size_, other.size_);
  }
  // Forgets the samples taken; their storage stays for the next take.
  void Clear() { size_ = 0; }
  // The number of samples the last take filled, valid or not.
  std::size_t size() const { return size_; }
  const T& operator[](std::size_t i) const { return samples_[i]; }
  const dds_sample_info_t& info(std::size_t i) const { return infos_[i]; }
  // Whether sample `i` carries data (false: a dispose or unregister notice).
  bool valid(std::size_t i) const { return infos_[i].valid_data; }

 private:
  friend class Reader<T>;
  void** buffers() { return buf_.data(); }
  dds_sample_info_t* infos() { return infos_.data(); }
  void set_size(std::size_t n) { size_ = n; }

  std::vector<T> samples_;  // zero-initialized C structs
  std::vector<void*> buf_;
  std::vector<dds_sample_info_t> infos_;
  std::size_t size_ = 0;
};

template <class T>
class Reader {
 public:
  // Creates a reader on `topic` with `qos` (a partition in it applies); throws DdsError.
  Reader(const Participant& participant, const Topic<T>& topic, const Qos& qos)
      : core_(participant.handle(), topic.handle(), qos.get(), topic.name()) {}

  // Blocks until a sample is available or `timeout` passes; true if one is.
  bool WaitForData(std::chrono::nanoseconds timeout) const { return core_.WaitForData(timeout); }

  // Takes at most `max` samples without copying; they stay valid while the Loan lives.
  Loan<T> TakeLoan(uint32_t max = 64) const {
    if (max == 0) throw std::invalid_argument("Reader::TakeLoan: max must be at least 1");
    Loan<T> loan(core_.handle(), max);
    loan.buffers()[0] = nullptr;
    loan.set_size(core_.Take(loan.buffers(), loan.infos(), max));
    return loan;
  }

  // Takes at most out.capacity() samples into `out` (replacing what it held); the count taken.
  std::size_t Take(Samples<T>& out) const {
    out.Clear();
    return TakeMore(out);
  }

  // Takes at most out.capacity() - out.size() more samples, after those `out` holds; the count
  // taken.
  std::size_t TakeMore(Samples<T>& out) const {
    const std::size_t held = out.size();
    const auto room = static_cast<uint32_t>(out.capacity() - held);
    if (room == 0) return 0;
    const uint32_t taken = core_.Take(out.buffers() + held, out.infos() + held, room);
    out.set_size(held + taken);
    return taken;
  }

  // The number of writers matched now.
  uint32_t MatchedWriters() const { return dds::MatchedWriters(handle()); }

  // Waits until at least `count` writers are matched; false after `timeout`.
  bool WaitForMatch(uint32_t count, std::chrono::nanoseconds timeout) const {
    return WaitForWriters(handle(), count, timeout);
  }

  dds_entity_t handle() const { return core_.handle(); }

 private:
  ReaderCore core_;
};

}  // namespace socnav::common::dds
