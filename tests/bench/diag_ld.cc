// scratch diagnostic, not committed
#include <cstdio>
#include <map>
#include <algorithm>
#include <vector>
#include <fstream>
#include <sstream>
#include <string>
#include "core/bmdp/belief_mdp.h"
#include "core/solvers/search_graph.h"
#include "core/solvers/solvers.h"
#include "proto/convert/convert.h"
using namespace gkplan;
int main(int argc, char** argv) {
  std::ifstream in(argv[1]);
  std::ostringstream text; text << in.rdbuf();
  v1::PlanRequest request;
  convert::ParseJson(text.str(), &request, argv[1]);
  Problem problem = convert::FromProto(request.problem());
  const int k = std::atoi(argv[2]);
  if (k >= 0) for (std::size_t j = 0; j < problem.belief.size(); ++j) problem.belief[j] = (int)j == k ? 1.0 : 0.0;
  const bool vi = argc > 3;
  if (vi) problem.options.max_expansions = 400000;
  BeliefMdp mdp(problem);
  SearchGraph graph(mdp);
  PlanResult r = vi ? SolveValueIteration(graph, Termination()) : SolveLaoStar(graph, Termination());
  std::printf("expansions %llu cost %.6f\n", (unsigned long long)r.stats.expansions, r.expected_cost);
  int hist[8] = {0}; int over = 0; double worst = 0;
  for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
    const auto& nd = graph.nodes()[n];
    if (!nd.expanded && !vi) continue;
    if (vi && !nd.expanded && !nd.goal) continue;
    double h = mdp.EvalHeuristic(graph.state(n), nd.mask, vi);
    if (h > nd.value + 1e-9) { ++over; worst = std::max(worst, h - nd.value); }
    int d = (int)std::lround(nd.value - h); if (d < 0) d = 0; if (d > 7) d = 7; hist[d]++;
  }
  std::printf("h>V on %d nodes (worst %.3f)\n", over, worst);
  for (int d = 0; d < 4; ++d) std::printf("V-h=%d: %d\n", d, hist[d]);
  if (vi) return 0;
  std::map<unsigned long long,int> bymask;
  for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) if (graph.nodes()[n].expanded) bymask[graph.nodes()[n].mask]++;
  std::vector<std::pair<int,unsigned long long>> v; for (auto& [m,c] : bymask) v.push_back({c,m});
  std::sort(v.rbegin(), v.rend());
  for (std::size_t i = 0; i < std::min<std::size_t>(12, v.size()); ++i) std::printf("mask %llx: %d\n", v[i].second, v[i].first);
  std::uint32_t n = 0; int g = mdp.goal_vertex();
  Eigen::Vector3d p0 = graph.state(0)[g].translation();
  for (int step = 0; step < 20 && k >= 0; ++step) {
    const auto& nd = graph.nodes()[n];
    Eigen::Vector3d p = graph.state(n)[g].translation();
    double h = mdp.EvalHeuristic(graph.state(n), nd.mask);
    std::printf("V %.3f h %.3f disp %.4f p %.3f %.3f %.3f\n", nd.value, h, (p - p0).norm(), p.x(), p.y(), p.z());
    if (nd.goal || nd.best < 0) break;
    n = graph.arcs()[graph.actions()[nd.best].arcs_begin].child;
  }
}
