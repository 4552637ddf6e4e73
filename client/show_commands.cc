// SPDX-License-Identifier: Apache-2.0
// `gkplan show FILE`: a PlanResponse JSON as a readable policy tree.
#include <Eigen/Core>
#include <memory>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "client/cli.h"
#include "client/show.h"
#include "core/util/format.h"

namespace gkplan::client {
namespace {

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

class PolicyPrinter {
 public:
  PolicyPrinter(const v1::PlanResponse& response, const v1::PlanRequest* request, int max_depth)
      : response_(response), request_(request), max_depth_(max_depth) {
    const auto& nodes = response_.policy().nodes();
    for (int k = 0; k < nodes.size(); ++k) index_.emplace(nodes[k].id(), k);
    if (request_ != nullptr) goal_vertex_ = request_->problem().goal().vertex();
    if (const v1::PolicyNode* start = Find(0)) {
      for (const v1::Vertex& vertex : start->vertices()) start_.push_back(Position(vertex));
    }
  }

  std::string Print() {
    const v1::PlanStats& stats = response_.stats();
    out_ << "status: " << v1::PlanStatus_Name(response_.status()) << '\n';
    if (!response_.request_id().empty()) out_ << "request: " << response_.request_id() << '\n';
    out_ << "expected cost: " << Fixed(response_.expected_cost(), 3) << '\n';
    out_ << "stats: " << stats.expansions() << " expansions, " << stats.sim_calls()
         << " SIM calls, solution size " << stats.solution_size() << ", "
         << Fixed(stats.planning_ms(), 1) << " ms (" << stats.iterations() << " iterations, "
         << stats.backups() << " backups, " << stats.states_generated()
         << " states generated)\n";
    if (Find(0) == nullptr) {
      out_ << "policy: no start node\n";
      return out_.str();
    }
    out_ << "policy: " << response_.policy().nodes_size() << " nodes; tree from node 0, depth "
         << max_depth_ << "; displacement = "
         << (goal_vertex_.empty() ? std::string("largest vertex move")
                                  : "goal vertex " + goal_vertex_)
         << " from its start [m]\n";
    PrintNode(0, 0, "");
    return out_.str();
  }

 private:
  const v1::PolicyNode* Find(std::uint32_t id) const {
    const auto it = index_.find(id);
    return it == index_.end() ? nullptr : &response_.policy().nodes(it->second);
  }

  std::string CandidateName(std::uint32_t c) const {
    if (request_ != nullptr && static_cast<int>(c) < request_->problem().candidates_size()) {
      const std::string& name = request_->problem().candidates(static_cast<int>(c)).name();
      if (!name.empty()) return name;
    }
    return "#" + std::to_string(c);
  }

  /// "goal moved 0.150 m" or "max moved 0.150 m (tag3)".
  std::string Displacement(const v1::PolicyNode& node) const {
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

  std::string Belief(const v1::PolicyNode& node) const {
    std::string text;
    for (int c = 0; c < node.belief_size(); ++c) {
      if (node.belief(c) <= 0.0) continue;
      if (!text.empty()) text += ", ";
      text += CandidateName(static_cast<std::uint32_t>(c)) + ": " + Fixed(node.belief(c), 3);
    }
    return "belief {" + text + "}";
  }

  std::string Describe(const v1::PolicyNode& node) const {
    std::string line = "node " + std::to_string(node.id()) + ":";
    if (node.goal()) line += " GOAL;";
    if (node.dead_end()) line += " DEAD END;";
    if (node.frontier()) line += " FRONTIER (not expanded);";
    if (node.action() >= 0) {
      const v1::Vec3& f = node.force();
      line += Format(" action {} force ({}, {}, {});", node.action(), Fixed(f.x(), 2),
                     Fixed(f.y(), 2), Fixed(f.z(), 2));
    }
    line += Format(" {}; value {}; {}", Displacement(node), Fixed(node.value(), 3), Belief(node));
    return line;
  }

  void PrintNode(std::uint32_t id, int depth, const std::string& indent) {
    const v1::PolicyNode* node = Find(id);
    if (node == nullptr) {
      out_ << "node " << id << ": missing from the policy\n";
      return;
    }
    if (!shown_.insert(id).second) {
      out_ << "node " << id << ": shown above\n";
      return;
    }
    out_ << Describe(*node) << '\n';
    if (node->outcomes_size() == 0) return;
    const std::string child_indent = indent + "  ";
    if (depth >= max_depth_) {
      out_ << child_indent << "... " << node->outcomes_size()
           << " branch(es) below depth " << max_depth_ << " (see --depth)\n";
      return;
    }
    for (const v1::Outcome& outcome : node->outcomes()) {
      std::string candidates;
      for (std::uint32_t c : outcome.candidates()) {
        candidates += (candidates.empty() ? "" : ", ") + CandidateName(c);
      }
      out_ << child_indent << "p=" << Fixed(outcome.probability(), 3) << " [" << candidates
           << "] -> ";
      PrintNode(outcome.node(), depth + 1, child_indent);
    }
  }

  const v1::PlanResponse& response_;
  const v1::PlanRequest* request_;
  int max_depth_;
  std::unordered_map<std::uint32_t, int> index_;
  std::vector<Eigen::Vector3d> start_;
  std::string goal_vertex_;
  std::unordered_set<std::uint32_t> shown_;
  std::ostringstream out_;
};

struct ShowArgs {
  std::string response;
  std::string request;
  int depth = 6;
};

}  // namespace

std::string SummarizePolicy(const v1::PlanResponse& response, const v1::PlanRequest* request,
                            int max_depth) {
  return PolicyPrinter(response, request, max_depth).Print();
}

void RegisterShowCommands(CLI::App& app, CliContext& ctx) {
  auto args = std::make_shared<ShowArgs>();
  CLI::App* command = app.add_subcommand("show", "Print a PlanResponse JSON as a policy tree");
  command->add_option("file", args->response, "PlanResponse JSON file (- = stdin)")->required();
  command->add_option("--request", args->request,
                      "The PlanRequest JSON it answers (for candidate names and the goal vertex)");
  command->add_option("--depth", args->depth, "Deepest level of the tree shown")
      ->check(CLI::NonNegativeNumber);
  AddBackendOptions(command, ctx);
  command->callback([args] {
    v1::PlanResponse response;
    ReadMessage(args->response, &response);
    v1::PlanRequest request;
    if (!args->request.empty()) ReadMessage(args->request, &request);
    WriteOutput("", SummarizePolicy(response, args->request.empty() ? nullptr : &request,
                                    args->depth));
  });
}

}  // namespace gkplan::client
