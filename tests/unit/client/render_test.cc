// SPDX-License-Identifier: Apache-2.0
// RenderPolicySvg on policies planned in-process for the bundled cabinets, and
// `gkplan render` run as a real process (GKPLAN_CLI_PATH).
#include "client/render.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <deque>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/scenarios/scenarios.h"
#include "proto/convert/convert.h"
#include "proto/convert/policy_check.h"
#include "tests/unit/client/run_process.h"

namespace gkplan::client {
namespace {

using ::gkplan::testing::ProcessResult;
using ::gkplan::testing::ReadFile;
using ::gkplan::testing::RunOptions;
using ::gkplan::testing::RunProcess;
using ::gkplan::testing::WriteFile;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

struct Planned {
  v1::PlanRequest request;
  v1::PlanResponse response;
};

Planned Plan(const std::string& scenario, std::uint64_t seed) {
  Planned planned;
  *planned.request.mutable_problem() = convert::ToProto(MakeScenario(scenario, seed).problem);
  planned.request.set_request_id(scenario);
  const grpc::Status status =
      convert::HandlePlan(planned.request, Termination{}, &planned.response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(convert::CheckPolicy(planned.request.problem(), planned.response), "") << scenario;
  return planned;
}

const Planned& Cabinet() {
  static const Planned planned = Plan("cabinet", 1);
  return planned;
}

const Planned& MaybeLockedCabinet() {
  static const Planned planned = Plan("maybe-locked-cabinet", 1);
  return planned;
}

/// Checks that `svg` is well-formed enough to be read as XML: every element
/// closed in order, one `<svg>` root, no stray '<' or '&' in text.
::testing::AssertionResult IsBalancedSvg(const std::string& svg) {
  std::vector<std::string> open;
  int roots = 0;
  std::size_t at = 0;
  while (at < svg.size()) {
    if (svg[at] == '&') {
      const std::size_t semi = svg.find(';', at);
      const std::string entity = svg.substr(at, semi == std::string::npos ? 1 : semi - at + 1);
      if (entity != "&amp;" && entity != "&lt;" && entity != "&gt;" && entity != "&quot;" &&
          entity != "&apos;") {
        return ::testing::AssertionFailure() << "bad entity at " << at << ": " << entity;
      }
      at = semi;
      continue;
    }
    if (svg[at] != '<') {
      ++at;
      continue;
    }
    const std::size_t end = svg.find('>', at);
    if (end == std::string::npos) return ::testing::AssertionFailure() << "unclosed tag at " << at;
    const std::string tag = svg.substr(at + 1, end - at - 1);
    if (tag.find('<') != std::string::npos) {
      return ::testing::AssertionFailure() << "'<' inside tag at " << at;
    }
    at = end + 1;
    if (tag.starts_with("?")) continue;
    if (tag.starts_with("/")) {
      const std::string name = tag.substr(1);
      if (open.empty() || open.back() != name) {
        return ::testing::AssertionFailure()
               << "</" << name << "> closes <" << (open.empty() ? "" : open.back()) << ">";
      }
      open.pop_back();
      continue;
    }
    const std::string name = tag.substr(0, tag.find_first_of(" \n/"));
    if (open.empty()) {
      ++roots;
      if (name != "svg") return ::testing::AssertionFailure() << "root element <" << name << ">";
    }
    if (!tag.ends_with("/")) open.push_back(name);
  }
  if (!open.empty()) return ::testing::AssertionFailure() << "<" << open.back() << "> unclosed";
  if (roots != 1) return ::testing::AssertionFailure() << roots << " root elements";
  return ::testing::AssertionSuccess();
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

/// Node ids reachable from node 0 in at most `depth` outcomes.
std::set<std::uint32_t> Reachable(const v1::PlanResponse& response, int depth) {
  std::map<std::uint32_t, const v1::PolicyNode*> nodes;
  for (const v1::PolicyNode& node : response.policy().nodes()) nodes[node.id()] = &node;
  std::map<std::uint32_t, int> seen{{0, 0}};
  std::deque<std::uint32_t> queue{0};
  while (!queue.empty()) {
    const std::uint32_t id = queue.front();
    queue.pop_front();
    if (seen[id] == depth) continue;
    for (const v1::Outcome& outcome : nodes.at(id)->outcomes()) {
      if (seen.emplace(outcome.node(), seen[id] + 1).second) queue.push_back(outcome.node());
    }
  }
  std::set<std::uint32_t> ids;
  for (const auto& [id, d] : seen) ids.insert(id);
  return ids;
}

std::string Fixed3(double value) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(3);
  out << value;
  return out.str();
}

TEST(RenderPolicySvg, CabinetPolicyIsBalancedSvg) {
  const std::string svg = RenderPolicySvg(Cabinet().response, &Cabinet().request, {});
  EXPECT_THAT(svg, StartsWith("<?xml"));
  EXPECT_TRUE(IsBalancedSvg(svg));
  EXPECT_EQ(Count(svg, "<svg "), 1);
  EXPECT_EQ(Count(svg, "</svg>"), 1);
}

TEST(RenderPolicySvg, OneNodeGroupPerReachableNodeWithinTheDepth) {
  for (int depth : {8, 2, 0}) {
    RenderOptions options;
    options.max_depth = depth;
    const std::string svg = RenderPolicySvg(Cabinet().response, &Cabinet().request, options);
    const std::set<std::uint32_t> expected = Reachable(Cabinet().response, depth);
    std::set<std::uint32_t> drawn;
    const std::regex node_re(R"re(<g class="node" data-id="(\d+)")re");
    for (auto it = std::sregex_iterator(svg.begin(), svg.end(), node_re);
         it != std::sregex_iterator(); ++it) {
      EXPECT_TRUE(drawn.insert(static_cast<std::uint32_t>(std::stoul((*it)[1]))).second)
          << "node " << (*it)[1] << " drawn twice";
    }
    EXPECT_EQ(drawn, expected) << "depth " << depth;
  }
}

TEST(RenderPolicySvg, GoalAndDeadEndCountsMatchThePolicy) {
  for (const Planned* planned : {&Cabinet(), &MaybeLockedCabinet()}) {
    const std::set<std::uint32_t> reachable = Reachable(planned->response, 8);
    int goals = 0;
    int dead_ends = 0;
    for (const v1::PolicyNode& node : planned->response.policy().nodes()) {
      if (!reachable.contains(node.id())) continue;
      goals += node.goal() ? 1 : 0;
      dead_ends += node.dead_end() ? 1 : 0;
    }
    ASSERT_GT(goals, 0);
    ASSERT_GT(dead_ends, 0) << "the cabinets have a candidate that cannot be opened";
    const std::string svg = RenderPolicySvg(planned->response, &planned->request, {});
    EXPECT_EQ(Count(svg, R"(data-kind="goal")"), goals);
    EXPECT_EQ(Count(svg, R"(data-kind="dead-end")"), dead_ends);
    EXPECT_EQ(Count(svg, ">GOAL</text>"), goals + 1) << "one per goal box and one in the legend";
    EXPECT_EQ(Count(svg, ">DEAD END</text>"), dead_ends + 1);
  }
}

TEST(RenderPolicySvg, EdgeLabelsCarryTheOutcomeProbabilitiesAndCandidates) {
  const Planned& planned = MaybeLockedCabinet();
  const std::string svg = RenderPolicySvg(planned.response, &planned.request, {});
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::string> labels;
  const std::regex edge_re(
      R"re(<g class="edge" data-from="(\d+)" data-to="(\d+)"[^>]*>.*?<text class="edge-label"[^>]*>([^<]*)</text>)re");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), edge_re);
       it != std::sregex_iterator(); ++it) {
    labels[{static_cast<std::uint32_t>(std::stoul((*it)[1])),
            static_cast<std::uint32_t>(std::stoul((*it)[2]))}] = (*it)[3];
  }
  int outcomes = 0;
  for (const v1::PolicyNode& node : planned.response.policy().nodes()) {
    for (const v1::Outcome& outcome : node.outcomes()) {
      ++outcomes;
      const auto it = labels.find({node.id(), outcome.node()});
      ASSERT_NE(it, labels.end()) << node.id() << " -> " << outcome.node();
      EXPECT_THAT(it->second, StartsWith("p=" + Fixed3(outcome.probability())));
      const std::string name =
          planned.request.problem().candidates(static_cast<int>(outcome.candidates(0))).name();
      EXPECT_THAT(it->second, HasSubstr(name));
    }
  }
  EXPECT_EQ(static_cast<int>(labels.size()), outcomes);
}

TEST(RenderPolicySvg, LegendListsEveryCandidateName) {
  const Planned& planned = MaybeLockedCabinet();
  const std::string svg = RenderPolicySvg(planned.response, &planned.request, {});
  EXPECT_EQ(Count(svg, R"(<text class="legend-name")"),
            planned.request.problem().candidates_size());
  for (const v1::Mechanism& candidate : planned.request.problem().candidates()) {
    EXPECT_THAT(svg, HasSubstr(">" + candidate.name() + "</text>"));
  }
}

TEST(RenderPolicySvg, TitleCarriesStatusCostAndStats) {
  const v1::PlanResponse& response = Cabinet().response;
  const std::string svg = RenderPolicySvg(response, &Cabinet().request, {});
  EXPECT_THAT(svg,
              HasSubstr("cabinet: OPTIMAL, expected cost " + Fixed3(response.expected_cost())));
  EXPECT_THAT(
      svg, HasSubstr(std::to_string(response.stats().expansions()) + " expansions, " +
                     std::to_string(response.stats().sim_calls()) + " SIM calls, solution size " +
                     std::to_string(response.stats().solution_size())));
  EXPECT_THAT(svg, HasSubstr("goal vertex " + Cabinet().request.problem().goal().vertex()));
}

TEST(RenderPolicySvg, NodesShowActionForceDisplacementAndValue) {
  const v1::PlanResponse& response = Cabinet().response;
  const std::string svg = RenderPolicySvg(response, &Cabinet().request, {});
  const v1::PolicyNode& start = response.policy().nodes(0);
  ASSERT_EQ(start.id(), 0u);
  EXPECT_THAT(svg, HasSubstr(">action " + std::to_string(start.action()) + "</text>"));
  EXPECT_THAT(svg, HasSubstr(">F (" + Fixed3(start.force().x()) + ", " + Fixed3(start.force().y()) +
                             ", " + Fixed3(start.force().z()) + ")</text>"));
  EXPECT_THAT(svg, HasSubstr(">value " + Fixed3(start.value()) + "</text>"));
  EXPECT_THAT(svg, HasSubstr(">goal moved 0.000 m</text>"));
}

TEST(RenderPolicySvg, BoxesDoNotOverlap) {
  for (const Planned* planned : {&Cabinet(), &MaybeLockedCabinet()}) {
    const std::string svg = RenderPolicySvg(planned->response, &planned->request, {});
    struct Box {
      double x, y, w, h;
    };
    std::vector<Box> boxes;
    const std::regex box_re(
        R"re(<g class="node"[^>]*>\n<rect class="box [a-z-]+" x="([-\d.]+)" y="([-\d.]+)" width="([\d.]+)" height="([\d.]+)")re");
    for (auto it = std::sregex_iterator(svg.begin(), svg.end(), box_re);
         it != std::sregex_iterator(); ++it) {
      boxes.push_back(
          {std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4])});
    }
    ASSERT_EQ(boxes.size(), Reachable(planned->response, 8).size());
    for (std::size_t a = 0; a < boxes.size(); ++a) {
      EXPECT_GE(boxes[a].x, 0.0);
      for (std::size_t b = a + 1; b < boxes.size(); ++b) {
        const bool apart =
            boxes[a].x + boxes[a].w <= boxes[b].x || boxes[b].x + boxes[b].w <= boxes[a].x ||
            boxes[a].y + boxes[a].h <= boxes[b].y || boxes[b].y + boxes[b].h <= boxes[a].y;
        EXPECT_TRUE(apart) << "boxes " << a << " and " << b << " overlap";
      }
    }
  }
}

TEST(RenderPolicySvg, DepthLimitLeavesAnEllipsisUnderEachCutNode) {
  RenderOptions options;
  options.max_depth = 2;
  const std::string svg = RenderPolicySvg(Cabinet().response, &Cabinet().request, options);
  // Layer 2 holds the four hinge/slide chains' second nodes; each goes on.
  int cut = 0;
  for (std::uint32_t id : Reachable(Cabinet().response, 2)) {
    if (Reachable(Cabinet().response, 1).contains(id)) continue;
    for (const v1::PolicyNode& node : Cabinet().response.policy().nodes()) {
      if (node.id() == id && node.outcomes_size() > 0) ++cut;
    }
  }
  ASSERT_GT(cut, 0);
  EXPECT_EQ(Count(svg, R"(<g class="cut")"), cut);
  EXPECT_THAT(svg, HasSubstr("... 1 outcome below depth 2"));
  EXPECT_TRUE(IsBalancedSvg(svg));
}

/// Node 0 pushes; candidate 0 reaches goal node 1, candidate 1 reaches node 2,
/// which leads back to node 0: a back edge.
v1::PlanResponse LoopingPolicy() {
  v1::PlanResponse response;
  response.set_status(v1::BUDGET_EXHAUSTED);
  for (std::uint32_t id : {0u, 1u, 2u}) {
    v1::PolicyNode* node = response.mutable_policy()->add_nodes();
    node->set_id(id);
    node->add_belief(id == 2 ? 0.0 : 0.5);
    node->add_belief(id == 2 ? 1.0 : 0.5);
    node->set_action(id == 1 ? -1 : 0);
  }
  response.mutable_policy()->mutable_nodes(1)->set_goal(true);
  auto outcome = [&](int from, std::uint32_t to, double p, std::uint32_t candidate) {
    v1::Outcome* o = response.mutable_policy()->mutable_nodes(from)->add_outcomes();
    o->set_node(to);
    o->set_probability(p);
    o->add_candidates(candidate);
  };
  outcome(0, 1, 0.5, 0);
  outcome(0, 2, 0.5, 1);
  outcome(2, 0, 1.0, 1);
  return response;
}

TEST(RenderPolicySvg, BackEdgeIsACurvedArrow) {
  const std::string svg = RenderPolicySvg(LoopingPolicy(), nullptr, {});
  EXPECT_TRUE(IsBalancedSvg(svg));
  const std::regex back_re(
      R"re(<g class="edge" data-from="2" data-to="0"[^>]*><path d="M[-\d.,]+ C)re");
  EXPECT_TRUE(std::regex_search(svg, back_re)) << svg;
  const std::regex down_re(
      R"re(<g class="edge" data-from="0" data-to="2"[^>]*><path d="M[-\d.,]+ L)re");
  EXPECT_TRUE(std::regex_search(svg, down_re));
}

TEST(RenderPolicySvg, WithoutTheRequestCandidatesAreIndices) {
  const std::string svg = RenderPolicySvg(LoopingPolicy(), nullptr, {});
  EXPECT_TRUE(
      std::regex_search(svg, std::regex(R"re(<text class="legend-name"[^>]*>#0</text>)re")));
  EXPECT_THAT(svg, HasSubstr(">p=0.500 #1</text>"));
  EXPECT_THAT(svg, HasSubstr("moved = largest vertex move"));
}

TEST(RenderPolicySvg, NamesAreEscaped) {
  v1::PlanRequest request;
  request.mutable_problem()->add_candidates()->set_name("a<b&c");
  request.mutable_problem()->add_candidates()->set_name("\"quoted\"");
  const std::string svg = RenderPolicySvg(LoopingPolicy(), &request, {});
  EXPECT_TRUE(IsBalancedSvg(svg));
  EXPECT_THAT(svg, HasSubstr(">a&lt;b&amp;c</text>"));
  EXPECT_THAT(svg, HasSubstr("&quot;quoted&quot;"));
  EXPECT_THAT(svg, Not(HasSubstr("a<b")));
}

TEST(RenderPolicySvg, EmptyPolicyHasNoStartNode) {
  v1::PlanResponse response;
  response.set_status(v1::INFEASIBLE);
  const std::string svg = RenderPolicySvg(response, nullptr, {});
  EXPECT_TRUE(IsBalancedSvg(svg));
  EXPECT_THAT(svg, HasSubstr("policy: INFEASIBLE"));
  EXPECT_THAT(svg, HasSubstr("no start node"));
  EXPECT_EQ(Count(svg, R"(<g class="node")"), 0);
}

// ------------------------------------------------------------ the CLI path

class RenderCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = ::testing::TempDir() + "gkplan_render_XXXXXX";
    ASSERT_NE(mkdtemp(templ.data()), nullptr);
    dir_ = templ;
    WriteFile(Path("cab.json"), convert::ToJson(Cabinet().request));
    WriteFile(Path("cab.policy.json"), convert::ToJson(Cabinet().response));
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

  /// Runs `gkplan args...` with PATH = `path` as its whole environment.
  ProcessResult Gkplan(const std::vector<std::string>& args, const std::string& path) {
    RunOptions options;
    options.environment = std::vector<std::string>{"PATH=" + path};
    return RunProcess(GKPLAN_CLI_PATH, args, dir_, options);
  }

  std::string dir_;
};

constexpr char kSystemPath[] = "/usr/local/bin:/usr/bin:/bin";

TEST_F(RenderCliTest, RenderWritesTheSvgFile) {
  const ProcessResult run = Gkplan(
      {"render", Path("cab.policy.json"), "--request", Path("cab.json"), "--out", Path("cab.svg")},
      kSystemPath);
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_TRUE(run.err.empty()) << run.err;
  const std::string svg = ReadFile(Path("cab.svg"));
  EXPECT_TRUE(IsBalancedSvg(svg));
  EXPECT_EQ(svg, RenderPolicySvg(Cabinet().response, &Cabinet().request, {}));
}

TEST_F(RenderCliTest, BadJsonExitsTwoNamingTheFile) {
  WriteFile(Path("bad.json"), "{\"status\": ");
  const ProcessResult run =
      Gkplan({"render", Path("bad.json"), "--out", Path("x.svg")}, kSystemPath);
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, StartsWith(Path("bad.json") + ": "));
  EXPECT_EQ(Count(run.err, "\n"), 1) << run.err;
  EXPECT_FALSE(std::filesystem::exists(Path("x.svg")));
}

TEST_F(RenderCliTest, MissingRequestFileExitsTwo) {
  const ProcessResult run =
      Gkplan({"render", Path("cab.policy.json"), "--request", Path("nope.json")}, kSystemPath);
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, StartsWith(Path("nope.json") + ": cannot read"));
}

TEST_F(RenderCliTest, PngWithoutRsvgConvertOnPathExitsOneNamingTheTool) {
  std::filesystem::create_directory(Path("empty-bin"));
  const ProcessResult run =
      Gkplan({"render", Path("cab.policy.json"), "--png", Path("cab.png")}, Path("empty-bin"));
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("rsvg-convert not found on PATH"));
  EXPECT_THAT(run.err, HasSubstr("librsvg2-bin"));
  EXPECT_EQ(Count(run.err, "\n"), 1) << run.err;
}

TEST_F(RenderCliTest, PngIsRasterisedWithRsvgConvert) {
  bool found = false;
  for (const char* dir : {"/usr/local/bin", "/usr/bin", "/bin"}) {
    found = found || std::filesystem::exists(std::string(dir) + "/rsvg-convert");
  }
  if (!found) GTEST_SKIP() << "rsvg-convert (librsvg2-bin) is not installed";
  const ProcessResult run =
      Gkplan({"render", Path("cab.policy.json"), "--request", Path("cab.json"), "--out",
              Path("cab.svg"), "--png", Path("cab.png")},
             kSystemPath);
  ASSERT_EQ(run.code, 0) << run.err;
  const std::string png = ReadFile(Path("cab.png"));
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_TRUE(IsBalancedSvg(ReadFile(Path("cab.svg"))));
}

}  // namespace
}  // namespace gkplan::client
