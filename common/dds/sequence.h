#pragma once
// Borrowed C sequences of the generated wire types (idl/socnav.h): a sequence that points at
// storage its caller owns, which DDS neither frees nor keeps (dds_write only reads it).

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace socnav::common::dds {

// Points `seq` at the `n` elements at `data`; their type must have the sequence element's size
// (bool columns may borrow uint8_t storage).
template <class Seq, class T>
void BorrowSequence(Seq* seq, T* data, std::size_t n) {
  using Elem = std::remove_pointer_t<decltype(seq->_buffer)>;
  static_assert(sizeof(Elem) == sizeof(T), "sequence element size");
  seq->_maximum = static_cast<uint32_t>(n);
  seq->_length = static_cast<uint32_t>(n);
  seq->_buffer = reinterpret_cast<Elem*>(data);
  seq->_release = false;
}

// BorrowSequence over every element of `v`.
template <class Seq, class T>
void BorrowSequence(Seq* seq, const std::vector<T>& v) {
  BorrowSequence(seq, const_cast<T*>(v.data()), v.size());
}

}  // namespace socnav::common::dds
