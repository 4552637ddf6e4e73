// SPDX-License-Identifier: Apache-2.0
// A DDS domain participant (Cyclone DDS) as an RAII value. This layer
// (robot_bridge/dds) is the only code of gkplan that calls the DDS C API.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

namespace gkplan::dds {

/// A DDS call that failed: the message names the call, what it was called on
/// and Cyclone's return code, e.g.
/// `dds_create_topic(rt/gkplan/candidates): Bad Parameter (-3)`.
class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& call, std::int32_t retcode);
  std::int32_t retcode() const { return retcode_; }

 private:
  std::int32_t retcode_;
};

/// Largest domain id the standard RTPS port mapping allows.
inline constexpr std::uint32_t kMaxDomainId = 232;

struct ParticipantOptions {
  /// DDS domain (ROS 2's ROS_DOMAIN_ID), 0..kMaxDomainId.
  std::uint32_t domain_id = 0;
  /// A Cyclone DDS XML configuration file (e.g. deploy/cyclonedds/loopback.xml).
  /// Empty: the CYCLONEDDS_URI environment variable, as every Cyclone DDS
  /// program reads it; neither: Cyclone's defaults (multicast discovery on
  /// the first usable interface).
  std::string config_file;
};

/// The domain id in $ROS_DOMAIN_ID when it holds a valid one, else 0, so
/// that gkplan and ROS 2 nodes started in one shell meet in one domain.
std::uint32_t DefaultDomainId();

/// A domain id in [first, kMaxDomainId] that no other caller of this function
/// on the machine holds: each id is reserved by an exclusive lock
/// (flock) on `<temp dir>/gkplan-dds-domain-<id>.lock`, kept until the
/// process exits, however it exits (the kernel drops the lock). The search
/// starts at an offset taken from the process id. Each call returns a
/// different id. For processes that start a private DDS system (tests,
/// `gkplan episode`) and must not hear another one running beside them.
/// @throws std::runtime_error when every id in the range is held, or first > kMaxDomainId.
std::uint32_t ReserveDomainId(std::uint32_t first = 1);

namespace internal {
struct ParticipantState;
}  // namespace internal

/// A participant in one DDS domain. The first participant of a domain in this
/// process creates the domain with its configuration; later participants of
/// the same domain share it and must ask for the same configuration. The
/// domain goes away with its last participant, and a participant lives on
/// while any Topic, Writer or Reader made from it does. Copies share one
/// participant. Thread-safe, as Cyclone's entities are.
class Participant {
 public:
  /// @throws InvalidArgument `domain_id: 300: expected 0..232`, or
  ///   `config_file: <path>: cannot read (...)`, or when the domain is already
  ///   open in this process with another configuration (naming both).
  /// @throws DdsError when Cyclone rejects the configuration
  ///   (`dds_create_domain(domain 3, config <path>): Error (-1)`; Cyclone logs
  ///   the offending XML element on stderr) or cannot create the participant.
  explicit Participant(const ParticipantOptions& options = {});

  std::uint32_t domain_id() const;
  /// The configuration file in use, or "" for CYCLONEDDS_URI / defaults.
  const std::string& config_file() const;

  /// For Topic, Writer and Reader.
  const std::shared_ptr<internal::ParticipantState>& state() const { return state_; }

 private:
  std::shared_ptr<internal::ParticipantState> state_;
};

}  // namespace gkplan::dds
