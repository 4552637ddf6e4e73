// SPDX-License-Identifier: Apache-2.0
#include "client/policy_view.h"

#include <sstream>

#include "core/util/format.h"

namespace gkplan::client {

std::string Fixed(double value, int digits) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << value;
  return out.str();
}

Eigen::Vector3d Position(const v1::Vertex& vertex) {
  const v1::Vec3& p = vertex.pose().position();
  return {p.x(), p.y(), p.z()};
}

PolicyView::PolicyView(const v1::PlanResponse& response, const v1::PlanRequest* request)
    : response_(response), request_(request) {
  const auto& nodes = response_.policy().nodes();
  for (int k = 0; k < nodes.size(); ++k) index_.emplace(nodes[k].id(), k);
  if (request_ != nullptr) goal_vertex_ = request_->problem().goal().vertex();
  if (const v1::PolicyNode* start = Find(0)) {
    for (const v1::Vertex& vertex : start->vertices()) start_.push_back(Position(vertex));
  }
}

const v1::PolicyNode* PolicyView::Find(std::uint32_t id) const {
  const auto it = index_.find(id);
  return it == index_.end() ? nullptr : &response_.policy().nodes(it->second);
}

std::string PolicyView::CandidateName(std::uint32_t c) const {
  if (request_ != nullptr && static_cast<int>(c) < request_->problem().candidates_size()) {
    const std::string& name = request_->problem().candidates(static_cast<int>(c)).name();
    if (!name.empty()) return name;
  }
  return "#" + std::to_string(c);
}

std::string PolicyView::Displacement(const v1::PolicyNode& node) const {
  const auto& vertices = node.vertices();
  if (vertices.size() != static_cast<int>(start_.size())) return "moved ?";
  double largest = 0.0;
  std::string largest_id;
  for (int k = 0; k < vertices.size(); ++k) {
    const double d = (Position(vertices[k]) - start_[static_cast<std::size_t>(k)]).norm();
    if (!goal_vertex_.empty() && vertices[k].id() == goal_vertex_) {
      return "goal moved " + Fixed(d, 3) + " m";
    }
    if (d > largest || largest_id.empty()) {
      largest = d;
      largest_id = vertices[k].id().empty() ? "#" + std::to_string(k) : vertices[k].id();
    }
  }
  return Format("max moved {} m ({})", Fixed(largest, 3), largest_id);
}

}  // namespace gkplan::client
