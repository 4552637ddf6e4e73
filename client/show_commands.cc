// SPDX-License-Identifier: Apache-2.0
// `gkplan show FILE`: a PlanResponse JSON as a readable policy tree.
#include <memory>
#include <sstream>
#include <unordered_set>

#include "client/cli.h"
#include "client/policy_view.h"
#include "client/show.h"
#include "core/util/format.h"

namespace gkplan::client {
namespace {

class PolicyPrinter {
 public:
  PolicyPrinter(const v1::PlanResponse& response, const v1::PlanRequest* request, int max_depth)
      : response_(response), view_(response, request), max_depth_(max_depth) {}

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
    if (view_.Find(0) == nullptr) {
      out_ << "policy: no start node\n";
      return out_.str();
    }
    out_ << "policy: " << response_.policy().nodes_size() << " nodes; tree from node 0, depth "
         << max_depth_ << "; displacement = "
         << (view_.goal_vertex().empty() ? std::string("largest vertex move")
                                         : "goal vertex " + view_.goal_vertex())
         << " from its start [m]\n";
    PrintNode(0, 0, "");
    return out_.str();
  }

 private:
  std::string Belief(const v1::PolicyNode& node) const {
    std::string text;
    for (int c = 0; c < node.belief_size(); ++c) {
      if (node.belief(c) <= 0.0) continue;
      if (!text.empty()) text += ", ";
      text += view_.CandidateName(static_cast<std::uint32_t>(c)) + ": " + Fixed(node.belief(c), 3);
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
    line += Format(" {}; value {}; {}", view_.Displacement(node), Fixed(node.value(), 3),
                   Belief(node));
    return line;
  }

  void PrintNode(std::uint32_t id, int depth, const std::string& indent) {
    const v1::PolicyNode* node = view_.Find(id);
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
        candidates += (candidates.empty() ? "" : ", ") + view_.CandidateName(c);
      }
      out_ << child_indent << "p=" << Fixed(outcome.probability(), 3) << " [" << candidates
           << "] -> ";
      PrintNode(outcome.node(), depth + 1, child_indent);
    }
  }

  const v1::PlanResponse& response_;
  PolicyView view_;
  int max_depth_;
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
