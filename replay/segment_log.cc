#include "replay/segment_log.h"

#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace socnav::replay {
namespace {

namespace fs = std::filesystem;

constexpr char kSegmentMagic[8] = {'S', 'N', 'A', 'V', 'S', 'E', 'G', '\0'};
constexpr uint32_t kSegmentVersion = 1;
constexpr std::size_t kSegmentHeaderBytes = 16;
constexpr uint32_t kRecordMagic = 0x9E3779B9u;
constexpr std::size_t kRecordHeaderBytes = 12;
constexpr uint32_t kMaxRecordBytes = 1u << 30;

std::string SegmentHeader() {
  std::string h(kSegmentMagic, sizeof(kSegmentMagic));
  h.append(reinterpret_cast<const char*>(&kSegmentVersion), 4);
  h.append(4, '\0');
  return h;
}

uint32_t Load32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

uint32_t RecordCrc(uint32_t length, const char* payload) {
  uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(&length), 4);
  return static_cast<uint32_t>(crc32(crc, reinterpret_cast<const Bytef*>(payload), length));
}

// The payload length of a valid record at `pos`, or -1 when there is none there.
int64_t ValidRecordAt(const std::string& data, std::size_t pos) {
  if (data.size() - pos < kRecordHeaderBytes) return -1;
  const char* p = data.data() + pos;
  if (Load32(p) != kRecordMagic) return -1;
  const uint32_t length = Load32(p + 4);
  if (length > kMaxRecordBytes || data.size() - pos - kRecordHeaderBytes < length) return -1;
  if (Load32(p + 8) != RecordCrc(length, p + kRecordHeaderBytes)) return -1;
  return length;
}

// The offset of the next valid record at or after `from`, or data.size() when there is none.
std::size_t NextValidRecord(const std::string& data, std::size_t from) {
  const char first = static_cast<char>(kRecordMagic & 0xFF);
  for (std::size_t pos = from; pos + kRecordHeaderBytes <= data.size(); ++pos) {
    const void* hit = std::memchr(data.data() + pos, first, data.size() - pos);
    if (hit == nullptr) break;
    pos = static_cast<const char*>(hit) - data.data();
    if (ValidRecordAt(data, pos) >= 0) return pos;
  }
  return data.size();
}

std::string Errno(const std::string& what, const std::string& path) {
  return "replay log: " + what + " " + path + ": " + std::strerror(errno);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SegmentLogError(Errno("cannot open", path));
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw SegmentLogError(Errno("cannot read", path));
  return data;
}

void TruncateFile(const std::string& path, uint64_t size, bool sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) throw SegmentLogError(Errno("cannot open", path));
  const bool ok = ::ftruncate(fd, static_cast<off_t>(size)) == 0 && (!sync || ::fsync(fd) == 0);
  const std::string error = ok ? "" : Errno("cannot truncate", path);
  ::close(fd);
  if (!ok) throw SegmentLogError(error);
}

void SyncDirectory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw SegmentLogError(Errno("cannot open directory", dir));
  const bool ok = ::fsync(fd) == 0;
  const std::string error = ok ? "" : Errno("cannot fsync directory", dir);
  ::close(fd);
  if (!ok) throw SegmentLogError(error);
}

// Segment numbers of the files named segment-<20 digits>.log in `dir`, ascending.
std::deque<uint64_t> ListSegments(const std::string& dir) {
  std::deque<uint64_t> out;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() != 32 || name.compare(0, 8, "segment-") != 0 ||
        name.compare(28, 4, ".log") != 0 ||
        !std::all_of(name.begin() + 8, name.begin() + 28,
                     [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    uint64_t index = 0;
    const char* digits = name.data() + 8;
    if (std::from_chars(digits, digits + 20, index).ec != std::errc()) {
      throw SegmentLogError("replay log: " + entry.path().string() +
                            ": the segment number is above 2^64 - 1; move the file away");
    }
    out.push_back(index);
  }
  if (ec) throw SegmentLogError("replay log: cannot list " + dir + ": " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

void Warn(RecoveryReport* report, const std::string& message) {
  std::fprintf(stderr, "replay log: warning: %s\n", message.c_str());
  report->warnings.push_back(message);
}

// Checks the segment header; returns false for a torn header (a prefix of it, last segment).
bool CheckHeader(const std::string& path, const std::string& data, bool last) {
  const std::string header = SegmentHeader();
  const std::size_t n = std::min(data.size(), kSegmentHeaderBytes);
  if (data.compare(0, std::min<std::size_t>(n, 8), header, 0, std::min<std::size_t>(n, 8)) != 0) {
    throw SegmentLogError("replay log: " + path +
                          " is not a socnav replay segment (bad header magic); move it out of "
                          "the log directory and restart");
  }
  if (data.size() < kSegmentHeaderBytes) {
    if (last && data.compare(0, n, header, 0, n) == 0) return false;
    throw SegmentLogError("replay log: " + path + " holds only " + std::to_string(data.size()) +
                          " bytes of a segment header; move it out of the log directory and "
                          "restart");
  }
  if (Load32(data.data() + 8) != kSegmentVersion) {
    throw SegmentLogError("replay log: " + path + " is segment format version " +
                          std::to_string(Load32(data.data() + 8)) + "; this build reads version " +
                          std::to_string(kSegmentVersion));
  }
  return true;
}

}  // namespace

std::string SegmentLog::SegmentPath(const std::string& directory, uint64_t index) {
  char name[40];
  std::snprintf(name, sizeof(name), "segment-%020" PRIu64 ".log", index);
  return (fs::path(directory) / name).string();
}

SegmentLog::SegmentLog(const SegmentLogOptions& options) : options_(options) {}

SegmentLog::~SegmentLog() { CloseActive(); }

std::unique_ptr<SegmentLog> SegmentLog::Open(const SegmentLogOptions& options,
                                             const ReplayFn& replay, RecoveryReport* report) {
  std::error_code ec;
  fs::create_directories(options.directory, ec);
  if (ec) {
    throw SegmentLogError("replay log: cannot create " + options.directory + ": " + ec.message());
  }
  std::unique_ptr<SegmentLog> log(new SegmentLog(options));
  log->segments_ = ListSegments(options.directory);
  *report = {};
  uint64_t last_size = 0;
  for (std::size_t i = 0; i < log->segments_.size(); ++i) {
    const uint64_t index = log->segments_[i];
    const bool last = i + 1 == log->segments_.size();
    const std::string path = SegmentPath(options.directory, index);
    const std::string data = ReadFile(path);
    ++report->segments;
    std::size_t end = data.size();
    if (!CheckHeader(path, data, last)) {
      end = 0;
    } else {
      std::size_t pos = kSegmentHeaderBytes;
      while (pos < data.size()) {
        const int64_t length = ValidRecordAt(data, pos);
        if (length >= 0) {
          replay({index, pos}, std::string_view(data.data() + pos + kRecordHeaderBytes,
                                                static_cast<std::size_t>(length)));
          ++report->records;
          pos += kRecordHeaderBytes + static_cast<std::size_t>(length);
          continue;
        }
        const std::size_t next = NextValidRecord(data, pos + 1);
        if (next == data.size() && last) {
          end = pos;
          break;
        }
        ++report->corrupt_records;
        Warn(report, path + ": skipped " + std::to_string(next - pos) +
                         " unreadable bytes at offset " + std::to_string(pos) +
                         (next == data.size() ? " (the rest of the file)" : ""));
        pos = next;
      }
    }
    if (end < data.size()) {
      report->torn_tail_bytes = data.size() - end;
      Warn(report, path + ": cut a torn tail of " + std::to_string(data.size() - end) +
                       " bytes at offset " + std::to_string(end));
      TruncateFile(path, end, options.fsync);
    }
    last_size = end;
  }
  log->counters_.segments = log->segments_.size();
  if (!log->segments_.empty()) log->OpenForAppend(log->segments_.back(), last_size);
  return log;
}

void SegmentLog::OpenForAppend(uint64_t index, uint64_t size) {
  const std::string path = SegmentPath(options_.directory, index);
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw SegmentLogError(Errno("cannot open for appending", path));
  active_ = index;
  active_size_ = size;
  if (size == 0) {
    const std::string header = SegmentHeader();
    if (::write(fd_, header.data(), header.size()) != static_cast<ssize_t>(header.size())) {
      throw SegmentLogError(Errno("cannot write the header of", path));
    }
    active_size_ = header.size();
  }
}

void SegmentLog::StartSegment(uint64_t index) {
  Sync();
  CloseActive();
  const std::string path = SegmentPath(options_.directory, index);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw SegmentLogError(Errno("cannot create", path));
  ::close(fd);
  segments_.push_back(index);
  ++counters_.segments;
  ++counters_.segments_created;
  OpenForAppend(index, 0);
  if (options_.fsync) {
    if (::fsync(fd_) != 0) throw SegmentLogError(Errno("cannot fsync", path));
    SyncDirectory(options_.directory);
  }
  if (options_.segment_preamble) WriteRecord(options_.segment_preamble());
}

LogPosition SegmentLog::Append(std::string_view payload) {
  const LogPosition where = AppendUnsynced(payload);
  Sync();
  return where;
}

void SegmentLog::Sync() {
  if (!unsynced_ || !options_.fsync) return;
  if (::fdatasync(fd_) != 0) {
    throw SegmentLogError(Errno("cannot fsync", SegmentPath(options_.directory, active_)));
  }
  ++counters_.fsyncs;
  unsynced_ = false;
}

LogPosition SegmentLog::AppendUnsynced(std::string_view payload) {
  if (payload.size() > kMaxRecordBytes) {
    throw SegmentLogError("replay log: a record of " + std::to_string(payload.size()) +
                          " bytes exceeds the limit of " + std::to_string(kMaxRecordBytes));
  }
  const uint64_t record_bytes = kRecordHeaderBytes + payload.size();
  if (fd_ < 0) {
    StartSegment(segments_.empty() ? 0 : segments_.back() + 1);
  } else if (active_size_ > kSegmentHeaderBytes &&
             active_size_ + record_bytes > options_.segment_bytes) {
    StartSegment(active_ + 1);
  }
  const LogPosition where{active_, active_size_};
  WriteRecord(payload);
  return where;
}

void SegmentLog::WriteRecord(std::string_view payload) {
  const auto length = static_cast<uint32_t>(payload.size());
  uint32_t header[3] = {kRecordMagic, length, RecordCrc(length, payload.data())};
  iovec iov[2] = {{header, kRecordHeaderBytes},
                  {const_cast<char*>(payload.data()), payload.size()}};
  int pending = 2;
  iovec* next = iov;
  while (pending > 0) {
    const ssize_t n = ::writev(fd_, next, pending);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string error = Errno("cannot append to", SegmentPath(options_.directory, active_));
      if (::ftruncate(fd_, static_cast<off_t>(active_size_)) != 0) {
        throw SegmentLogError(error + " (and could not cut the partial record)");
      }
      throw SegmentLogError(error);
    }
    auto left = static_cast<std::size_t>(n);
    while (pending > 0 && left >= next->iov_len) {
      left -= next->iov_len;
      ++next;
      --pending;
    }
    if (pending > 0) {
      next->iov_base = static_cast<char*>(next->iov_base) + left;
      next->iov_len -= left;
    }
  }
  unsynced_ = true;
  active_size_ += kRecordHeaderBytes + payload.size();
  ++counters_.appends;
  counters_.bytes += kRecordHeaderBytes + payload.size();
}

std::size_t SegmentLog::DeleteSegmentsBefore(uint64_t segment) {
  std::size_t deleted = 0;
  while (!segments_.empty() && segments_.front() < segment &&
         (fd_ < 0 || segments_.front() != active_)) {
    const std::string path = SegmentPath(options_.directory, segments_.front());
    if (::unlink(path.c_str()) != 0) throw SegmentLogError(Errno("cannot delete", path));
    segments_.pop_front();
    --counters_.segments;
    ++counters_.segments_deleted;
    ++deleted;
  }
  return deleted;
}

void SegmentLog::CloseActive() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

}  // namespace socnav::replay
