// Helpers to fill and read the idlc-generated C structs: bounded strings
// (char[N+1]) and sequences ({_maximum, _length, _buffer, _release}).
#pragma once

#include <array>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace lift::dds {

// Copies s into a bounded IDL string; false (and truncated) when too long.
template <size_t N>
bool SetString(char (&dst)[N], std::string_view s) {
  const size_t n = s.size() < N - 1 ? s.size() : N - 1;
  std::memcpy(dst, s.data(), n);
  dst[n] = '\0';
  return n == s.size();
}

template <size_t N>
std::string GetString(const char (&src)[N]) {
  return std::string(src, strnlen(src, N));
}

// Points a sequence at app-owned memory without copying; the buffer must
// outlive every use of the sample (dds_write copies during the call).
template <typename Seq, typename V>
void Borrow(Seq* seq, V* data, size_t n) {
  seq->_buffer = const_cast<std::remove_const_t<V>*>(data);
  seq->_length = static_cast<uint32_t>(n);
  seq->_maximum = static_cast<uint32_t>(n);
  seq->_release = false;
}
template <typename Seq, typename V>
void Borrow(Seq* seq, const std::vector<V>& data) {
  Borrow(seq, data.data(), data.size());
}

template <typename Seq>
auto SeqToVector(const Seq& seq) {
  using V = std::remove_pointer_t<decltype(seq._buffer)>;
  return std::vector<V>(seq._buffer, seq._buffer + seq._length);
}

// Sequence of bounded strings <-> std::vector<std::string>. Storage for the
// C side is kept in `storage` (must outlive the sample).
template <typename Seq, size_t N>
void BorrowStrings(Seq* seq, const std::vector<std::string>& values, std::vector<std::array<char, N>>* storage) {
  storage->assign(values.size(), {});
  for (size_t i = 0; i < values.size(); ++i) {
    const size_t n = values[i].size() < N - 1 ? values[i].size() : N - 1;
    std::memcpy((*storage)[i].data(), values[i].data(), n);
    (*storage)[i][n] = '\0';
  }
  seq->_buffer = reinterpret_cast<decltype(seq->_buffer)>(storage->data());
  seq->_length = static_cast<uint32_t>(values.size());
  seq->_maximum = static_cast<uint32_t>(values.size());
  seq->_release = false;
}

template <typename Seq>
std::vector<std::string> StringsToVector(const Seq& seq) {
  std::vector<std::string> out;
  out.reserve(seq._length);
  for (uint32_t i = 0; i < seq._length; ++i) out.push_back(GetString(seq._buffer[i]));
  return out;
}

}  // namespace lift::dds
