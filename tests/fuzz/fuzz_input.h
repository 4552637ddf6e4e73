// SPDX-License-Identifier: Apache-2.0
// What the fuzz targets of tests/fuzz share: reading a fuzzer's bytes as a
// gkplan.v1 message (protobuf JSON when the first non-blank byte is '{', the
// binary wire format otherwise), and the check that turns a broken contract
// into a crash the fuzzer reports.
#pragma once

#include <google/protobuf/message.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace gkplan::fuzz {

/// True when `data` reads as JSON text (first non-blank byte '{').
inline bool LooksLikeJson(const std::uint8_t* data, std::size_t size) {
  for (std::size_t k = 0; k < size; ++k) {
    const char c = static_cast<char>(data[k]);
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    return c == '{';
  }
  return false;
}

/// Decodes `data` into `msg` the way gkplan reads requests: JSON through
/// protobuf's JsonStringToMessage (as `gkplan plan --request` does), binary
/// through ParseFromArray (as gRPC does). False when the bytes do not decode.
inline bool Decode(const std::uint8_t* data, std::size_t size, google::protobuf::Message* msg) {
  if (LooksLikeJson(data, size)) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    return google::protobuf::util::JsonStringToMessage(text, msg).ok();
  }
  return msg->ParseFromArray(data, static_cast<int>(size));
}

/// Aborts with `what` when `ok` is false: a contract of the code under test
/// was broken (e.g. a handler answered INTERNAL), which the fuzzer must
/// report like a crash.
inline void Require(bool ok, const std::string& what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz: contract broken: %s\n", what.c_str());
  std::abort();
}

}  // namespace gkplan::fuzz

namespace gkplan::fuzz {

/// Reads typed fields off the front of a fuzzer's bytes (like LLVM's
/// FuzzedDataProvider, which gcc builds lack); past the end it gives zeros.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  template <typename T>
  T Take() {
    T value{};
    const std::size_t n = std::min(sizeof(T), size_ - used_);
    std::memcpy(&value, data_ + used_, n);
    used_ += n;
    return value;
  }
  /// A string of at most `max` bytes: its length is the next byte.
  std::string TakeString(std::size_t max) {
    const std::size_t n = std::min<std::size_t>({Take<std::uint8_t>(), max, size_ - used_});
    std::string s(reinterpret_cast<const char*>(data_ + used_), n);
    used_ += n;
    return s;
  }
  /// Everything not read yet.
  std::string Rest() {
    std::string s(reinterpret_cast<const char*>(data_ + used_), size_ - used_);
    used_ = size_;
    return s;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t used_ = 0;
};

}  // namespace gkplan::fuzz
