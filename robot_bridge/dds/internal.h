// SPDX-License-Identifier: Apache-2.0
// What participant.cc, topics.cc and the codecs share; includes the DDS C API,
// so it is included by robot_bridge/dds/*.cc only.
#pragma once

#include <dds/dds.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <optional>
#include <string>

#include "robot_bridge/dds/messages.h"
#include "robot_bridge/dds/participant.h"

namespace gkplan::dds::internal {

/// Returns `rc` when it is not negative; else throws DdsError(call, rc).
dds_return_t Check(dds_return_t rc, const std::string& call);

/// Validate(CandidateSet)'s checks of the stamp and of candidate_names
/// against prior (messages.cc); candidates.cc adds the problem's.
std::optional<std::string> CheckCandidateFields(const CandidateSet& msg);

/// The "gkplan-dds" logger (stderr), created on first use.
spdlog::logger& Log();

struct DomainLease;

/// The participant entity and the domain it keeps open.
struct ParticipantState {
  ParticipantState() = default;
  ParticipantState(const ParticipantState&) = delete;
  ParticipantState& operator=(const ParticipantState&) = delete;
  ~ParticipantState();

  std::uint32_t domain_id = 0;
  std::string config_file;
  dds_entity_t participant = 0;
  std::unique_ptr<DomainLease> domain;
};

}  // namespace gkplan::dds::internal
