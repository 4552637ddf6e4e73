// SPDX-License-Identifier: Apache-2.0
// A PlanResponse's policy as `gkplan show` and `gkplan render` read it: nodes
// by id, candidate names, and how far each node moved the object.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "gkplan/v1/gkplan.pb.h"

namespace gkplan::client {

/// `value` in fixed notation with `digits` decimals ("0.150" for 0.15, 3).
std::string Fixed(double value, int digits);

/// The position of `vertex` [m], in the frame its pose is given in.
Eigen::Vector3d Position(const v1::Vertex& vertex);

/// Read-only lookups over the policy of a response and the optional request
/// that produced it. Holds references: `response` and `request` must outlive
/// the view.
class PolicyView {
 public:
  /// @param request the request that produced `response`, or nullptr; it
  ///   gives candidate names and the goal vertex.
  PolicyView(const v1::PlanResponse& response, const v1::PlanRequest* request);

  /// The policy node with id `id`, or nullptr when the policy has none.
  const v1::PolicyNode* Find(std::uint32_t id) const;

  /// The name of candidate `c` in the request, or "#c" without a request,
  /// for an index past its candidates, or for an empty name.
  std::string CandidateName(std::uint32_t c) const;

  /// How far `node` moved the object from node 0: "goal moved 0.150 m" (the
  /// goal vertex's move [m], with a request) or "max moved 0.150 m (tag3)"
  /// (the largest vertex move [m] and that vertex's id, "#k" when unnamed).
  /// "moved ?" when `node` and node 0 have different vertex counts.
  std::string Displacement(const v1::PolicyNode& node) const;

  /// The vertex positions of node 0 [m], empty without node 0.
  const std::vector<Eigen::Vector3d>& start() const { return start_; }
  /// The request's goal vertex id, empty without a request.
  const std::string& goal_vertex() const { return goal_vertex_; }

 private:
  const v1::PlanResponse& response_;
  const v1::PlanRequest* request_;
  std::unordered_map<std::uint32_t, int> index_;  // node id -> index in policy().nodes()
  std::vector<Eigen::Vector3d> start_;
  std::string goal_vertex_;
};

}  // namespace gkplan::client
