// SPDX-License-Identifier: Apache-2.0
// What the DDS tests share: every test runs Cyclone DDS on loopback
// (deploy/cyclonedds/loopback.xml through CYCLONEDDS_URI) in a domain of its
// own process, so tests running in parallel do not see each other.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "robot_bridge/dds/topics.h"

namespace gkplan::testing {

/// Generous bound on discovery and delivery on loopback [s]; tests never
/// assert on time, this only keeps a broken build from hanging.
inline constexpr std::chrono::seconds kPatience{20};

/// This process's domain, 10..232, reserved (dds::ReserveDomainId) so that
/// tests ctest runs side by side never share one.
inline std::uint32_t TestDomainId() {
  static const std::uint32_t id = dds::ReserveDomainId(10);
  return id;
}

/// CYCLONEDDS_URI as the tests set it.
inline std::string LoopbackUri() { return std::string("file://") + GKPLAN_DDS_LOOPBACK_CONFIG; }

/// Sets CYCLONEDDS_URI to the loopback configuration before every test.
class DdsTest : public ::testing::Test {
 protected:
  void SetUp() override { setenv("CYCLONEDDS_URI", LoopbackUri().c_str(), 1); }
  dds::ParticipantOptions Options() const { return {TestDomainId(), ""}; }
};

/// Waits until `writer` and `reader` have matched each other.
template <class T>
::testing::AssertionResult Matched(dds::Writer<T>& writer, dds::Reader<T>& reader) {
  if (!writer.WaitForReaders(1, kPatience)) return ::testing::AssertionFailure() << T::kName << ": no reader matched";
  if (!reader.WaitForWriters(1, kPatience)) return ::testing::AssertionFailure() << T::kName << ": no writer matched";
  return ::testing::AssertionSuccess();
}

/// Takes from `reader` until it has dropped `count` samples in all; fails if
/// a valid sample comes first or kPatience passes.
template <class T>
::testing::AssertionResult DropsReach(dds::Reader<T>& reader, std::uint64_t count) {
  const auto deadline = std::chrono::steady_clock::now() + kPatience;
  while (reader.dropped() < count) {
    if (reader.Take(std::chrono::milliseconds(50))) {
      return ::testing::AssertionFailure() << T::kName << ": a sample got through instead of being dropped";
    }
    if (std::chrono::steady_clock::now() > deadline) {
      return ::testing::AssertionFailure() << T::kName << ": " << reader.dropped() << " dropped, expected " << count;
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace gkplan::testing
