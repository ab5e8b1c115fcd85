#pragma once
// The two sides of a FuzzedDataProvider input, behind one interface, so that a fuzz target's
// reading code and the corpus generator (make_corpus.cc) share one definition of the layout: a
// target writes `template <class IO> void Visit(IO& io, Input& x)` once; FdpReader fills `x`
// from fuzzer bytes as the target always did, FdpWriter turns a valid `x` (made with the
// project's encoders) into the bytes FdpReader reads back as it.
//
// FuzzedDataProvider takes integers from the end of the input and strings from the front, so
// FdpWriter keeps two buffers and joins them (front, then the back ones reversed) in Bytes().
// Each call of the interface takes the value by reference: FdpReader overwrites it, FdpWriter
// reads it (and, for floats, sets it to the value FdpReader will produce from the written bits).

#include <fuzzer/FuzzedDataProvider.h>

#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace socnav::fuzz {

// Keeps min and max out of template argument deduction: the value's type decides.
template <class T>
using Same = typename std::common_type<T>::type;

class FdpReader {
 public:
  FdpReader(const uint8_t* data, std::size_t size) : in_(data, size) {}

  template <class T>
  void Int(T& v, Same<T> min, Same<T> max) {
    v = in_.ConsumeIntegralInRange<T>(min, max);
  }
  template <class T>
  void Int(T& v) {
    v = in_.ConsumeIntegral<T>();
  }
  void Bool(bool& v) { v = in_.ConsumeBool(); }
  template <class T>
  void Float(T& v, Same<T> min, Same<T> max) {
    v = in_.ConsumeFloatingPointInRange<T>(min, max);
  }
  template <class T>
  void AnyFloat(T& v) {
    v = in_.ConsumeFloatingPoint<T>();
  }
  void String(std::string& s, std::size_t max_length) {
    s = in_.ConsumeRandomLengthString(max_length);
  }
  void Rest(std::string& s) { s = in_.ConsumeRemainingBytesAsString(); }

  // Bytes no call has taken (0 when an input is read exactly as it was written).
  std::size_t remaining() { return in_.remaining_bytes(); }

 private:
  FuzzedDataProvider in_;
};

class FdpWriter {
 public:
  template <class T>
  void Int(T& v, Same<T> min, Same<T> max) {
    static_assert(std::is_integral_v<T> && sizeof(T) <= sizeof(uint64_t));
    if (v < min || v > max) throw std::invalid_argument("FdpWriter::Int: value outside range");
    // As ConsumeIntegralInRange: one byte per 8 bits of the range, most significant first,
    // taken from the end; the value (minus min) is its own remainder modulo range + 1.
    const uint64_t range = static_cast<uint64_t>(max) - static_cast<uint64_t>(min);
    const uint64_t offset_value = static_cast<uint64_t>(v) - static_cast<uint64_t>(min);
    std::size_t bytes = 0;
    for (std::size_t bit = 0; bit < sizeof(T) * CHAR_BIT && (range >> bit) > 0; bit += CHAR_BIT) {
      ++bytes;
    }
    for (std::size_t i = bytes; i-- > 0;) {
      PushBack(static_cast<uint8_t>(offset_value >> (i * CHAR_BIT)));
    }
  }
  template <class T>
  void Int(T& v) {
    Int(v, std::numeric_limits<T>::min(), std::numeric_limits<T>::max());
  }
  void Bool(bool& v) {
    uint8_t byte = v ? 1 : 0;
    Int(byte);
  }
  // A float in [min, max] as ConsumeFloatingPointInRange makes it from a uint32: the nearest
  // of 2^20 evenly spaced values (multiples of 4096, exact as floats, so that reading the
  // result back and writing it again gives the same bits); `v` becomes that value.
  template <class T>
  void Float(T& v, Same<T> min, Same<T> max) {
    static_assert(std::is_same_v<T, float>, "FdpWriter::Float: float only");
    if (max > 0 && min < 0 && max > min + std::numeric_limits<T>::max()) {
      throw std::invalid_argument("FdpWriter::Float: ranges wider than a float are not written");
    }
    if (!(v >= min && v <= max)) throw std::invalid_argument("FdpWriter::Float: outside range");
    constexpr double kSteps = 1 << 20;
    const double p = (static_cast<double>(v) - min) / (static_cast<double>(max) - min);
    const auto step = static_cast<uint64_t>(std::llround(p * kSteps));
    uint32_t bits = step >= (uint64_t{1} << 20) ? std::numeric_limits<uint32_t>::max()
                                                : static_cast<uint32_t>(step << 12);
    Int(bits);
    T probability = static_cast<T>(bits);
    probability /= static_cast<T>(std::numeric_limits<uint32_t>::max());
    const T range = max - min;
    v = min + range * probability;
  }
  template <class T>
  void AnyFloat(T&) {
    throw std::invalid_argument("FdpWriter::AnyFloat: write values through Float instead");
  }
  // As ConsumeRandomLengthString reads it: a backslash doubled, and a backslash and another
  // byte ending a string shorter than max_length.
  void String(std::string& s, std::size_t max_length) {
    if (s.size() > max_length) throw std::invalid_argument("FdpWriter::String: too long");
    CheckFrontOpen();
    for (const char c : s) {
      front_ += c;
      if (c == '\\') front_ += '\\';
    }
    if (s.size() < max_length) front_ += "\\.";
  }
  // The rest of the input; nothing may be written after it (the reader would take it here).
  void Rest(std::string& s) {
    CheckFrontOpen();
    front_ += s;
    closed_ = true;
  }

  std::string Bytes() const { return front_ + std::string(back_.rbegin(), back_.rend()); }

 private:
  void PushBack(uint8_t byte) {
    if (closed_) throw std::logic_error("FdpWriter: a value written after Rest");
    back_ += static_cast<char>(byte);
  }
  void CheckFrontOpen() const {
    if (closed_) throw std::logic_error("FdpWriter: a value written after Rest");
  }

  std::string front_;
  std::string back_;  // in the order the reader takes them
  bool closed_ = false;
};

// A float mostly in [-2, 2], sometimes anything (NaN, infinities): one flag, then the value.
template <class IO>
void VisitMostlyBoundedFloat(IO& io, float& v) {
  bool bounded = v >= -2.0f && v <= 2.0f;
  io.Bool(bounded);
  if (bounded) {
    io.Float(v, -2.0f, 2.0f);
  } else {
    io.AnyFloat(v);
  }
}

}  // namespace socnav::fuzz
