// SPDX-License-Identifier: Apache-2.0
// Deterministic byte mutations of fuzz inputs, for the fuzz targets'
// standalone driver and the malformed-request storm of the integration
// tests: bit flips, interesting bytes and integers, chunk erase, duplicate
// and insert, JSON tokens (NaN, infinity, huge counts, nesting), number
// replacement and splices of two inputs. Same seed, same sequence.
#pragma once

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace gkplan::fuzz {

using Bytes = std::vector<std::uint8_t>;

/// Tokens that matter to the decoders: JSON syntax and the numbers that break
/// arithmetic (NaN, infinity, huge counts, negative zero).
inline const std::vector<std::string> kTokens = {
    "{", "}", "[", "]", ",", ":", "\"", "null", "true", "false", "\"NaN\"", "\"Infinity\"",
    "\"-Infinity\"", "1e308", "-1e308", "1e-320", "-0", "0", "4294967295", "18446744073709551615",
    "-1", "2147483648", "\"\"", "\"id\"", "\"edges\"", "\"modes\"", "\"when\"", "\"belief\"",
    "\"candidates\"", "\"vertices\""};

/// Mutates inputs with a seeded std::mt19937_64; `max_len` [bytes] caps the result.
class Mutator {
 public:
  Mutator(std::uint64_t seed, std::size_t max_len) : rng_(seed), max_len_(max_len) {}

  Bytes Mutate(Bytes input, const Bytes& other) {
    const int rounds = 1 + static_cast<int>(Pick(4));
    for (int r = 0; r < rounds; ++r) MutateOnce(input, other);
    if (input.size() > max_len_) input.resize(max_len_);
    return input;
  }

 private:
  std::size_t Pick(std::size_t n) { return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }

  void MutateOnce(Bytes& b, const Bytes& other) {
    switch (Pick(8)) {
      case 0:  // flip a bit
        if (!b.empty()) b[Pick(b.size())] ^= static_cast<std::uint8_t>(1u << Pick(8));
        break;
      case 1: {  // an interesting byte
        static const std::uint8_t kBytes[] = {0x00, 0x01, 0x7f, 0x80, 0xff, '"', '{', '}', '\\', '-', 'e'};
        if (!b.empty()) b[Pick(b.size())] = kBytes[Pick(sizeof(kBytes))];
        break;
      }
      case 2: {  // erase a chunk
        if (b.empty()) break;
        const std::size_t at = Pick(b.size());
        const std::size_t n = 1 + Pick(std::min<std::size_t>(b.size() - at, 64));
        b.erase(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + n));
        break;
      }
      case 3: {  // duplicate a chunk (repeated fields, deep nesting)
        if (b.empty()) break;
        const std::size_t at = Pick(b.size());
        const std::size_t n = 1 + Pick(std::min<std::size_t>(b.size() - at, 256));
        const Bytes chunk(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + n));
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(Pick(b.size() + 1)), chunk.begin(), chunk.end());
        break;
      }
      case 4: {  // insert a token
        const std::string& t = kTokens[Pick(kTokens.size())];
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(Pick(b.size() + 1)), t.begin(), t.end());
        break;
      }
      case 5: {  // replace a number (or any run of digits) by a token
        if (b.empty()) break;
        std::size_t at = Pick(b.size());
        while (at < b.size() && !(std::isdigit(b[at]) != 0)) ++at;
        std::size_t end = at;
        while (end < b.size() && (std::isdigit(b[end]) != 0 || b[end] == '.' || b[end] == 'e' || b[end] == '-')) ++end;
        const std::string& t = kTokens[10 + Pick(12)];  // NaN, infinities and numbers
        b.erase(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(end));
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), t.begin(), t.end());
        break;
      }
      case 6: {  // overwrite with a little-endian integer (binary lengths and varints)
        static const std::uint64_t kInts[] = {0, 1, 0x7f, 0x80, 0xffff, 0x7fffffff, 0xffffffff, ~0ull};
        const std::uint64_t v = kInts[Pick(std::size(kInts))];
        const std::size_t n = 1 + Pick(8);
        if (b.size() < n) break;
        const std::size_t at = Pick(b.size() - n + 1);
        std::memcpy(b.data() + at, &v, n);
        break;
      }
      default: {  // splice with another input
        if (other.empty() || b.empty()) break;
        const std::size_t cut = Pick(b.size());
        const std::size_t from = Pick(other.size());
        b.resize(cut);
        b.insert(b.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
        break;
      }
    }
  }

  std::mt19937_64 rng_;
  std::size_t max_len_;
};

}  // namespace gkplan::fuzz
