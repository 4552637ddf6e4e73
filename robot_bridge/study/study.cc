// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/study/study.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "core/scenarios/scenarios.h"
#include "core/sim/simulator.h"
#include "core/util/format.h"
#include "robot_bridge/executive/kinematic_world.h"
#include "robot_bridge/executive/render.h"
#include "robot_bridge/executive/true_candidate.h"
#include "robot_bridge/reach/arm_reachability.h"
#include "robot_bridge/reach/pr2.h"
#include "robot_bridge/simworld/world.h"

namespace gkplan::study {
namespace {

struct ObjectEntry {
  const char* object;
  const char* scenario;
};

constexpr std::array<ObjectEntry, 5> kObjects{{
    {"cabinet", "cabinet"},
    {"drawer", "drawer"},
    {"latched-door", "latched-door"},
    {"fridge", "fridge"},
    {"maybe-locked", "maybe-locked-cabinet"},
}};

const ObjectEntry& Entry(const std::string& object, const std::string& path) {
  std::string known;
  for (const ObjectEntry& e : kObjects) {
    if (object == e.object) return e;
    known += (known.empty() ? "" : ", ") + std::string(e.object);
  }
  throw InvalidArgument(Format("{}: unknown object '{}' (expected one of {})", path, object, known));
}

/// q-quantile of `v` with linear interpolation between order statistics.
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

double Mean(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Number(double x, int precision) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(precision) << x;
  return out.str();
}

/// Standard error of the mean of `v` (0 for fewer than two values).
double StandardError(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = Mean(v);
  double ss = 0.0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
}

/// The options of `strategy`'s planner in a study run with `options`.
StrategyOptions StrategyOptionsOf(Strategy strategy, const StudyOptions& options) {
  StrategyOptions so;
  so.max_expansions = strategy == Strategy::kValueIteration ? options.vi_max_expansions : options.max_expansions;
  so.position_sigma = options.executive.position_sigma;
  so.orientation_sigma = options.executive.orientation_sigma;
  return so;
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(Format("{}: cannot write", path));
}

}  // namespace

std::vector<std::string> StudyObjects() {
  std::vector<std::string> out;
  for (const ObjectEntry& e : kObjects) out.emplace_back(e.object);
  return out;
}

std::string ScenarioOf(const std::string& object, const std::string& path) { return Entry(object, path).scenario; }

std::uint64_t TrialSeed(std::uint64_t seed, int trial) {
  // SplitMix64 of the seed and the trial: neighbouring seeds share no trials.
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(trial) + 1;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return (z ^ (z >> 31)) % 1000000007ULL;
}

Trial MakeTrial(const std::string& object, std::uint64_t seed, int trial, const executive::PerceiveOptions& perceive) {
  const ObjectEntry& e = Entry(object, "object");
  Trial t;
  t.object = object;
  t.trial = trial;
  t.seed = TrialSeed(seed, trial);
  const Scenario s = MakeScenario(e.scenario, t.seed);
  t.world = MakeWorld(s);
  t.world.camera.noise_seed = t.seed;
  t.openable = executive::FirstAxis(t.world.truth, t.world.vertices).has_value();
  const simworld::SimWorld world(t.world);
  executive::PerceivedProblem perceived = executive::PerceiveProblem(world, perceive);
  t.problem = std::move(perceived.problem);
  t.observe = std::move(perceived.observe);
  t.warnings = std::move(perceived.warnings);
  t.true_candidate = executive::TrueCandidate(t.world.truth, t.problem.vertices, t.problem.candidates);
  if (t.true_candidate.empty()) t.true_candidate = executive::TrueCandidateByAxis(t.world, t.problem);
  return t;
}

bool StudySuccess(const Trial& trial, const executive::EpisodeResult& result) {
  if (trial.openable) return result.success;
  return result.stop == executive::StopReason::kCannotOpen;
}

executive::EpisodeResult RunTrialEpisode(const Trial& trial, Strategy strategy, const StudyOptions& options,
                                         executive::Planner* planner) {
  if (trial.problem.candidates.empty()) {
    executive::EpisodeResult r;
    r.stop = executive::StopReason::kWorldError;
    r.reason = "no candidates perceived";
    for (const std::string& w : trial.warnings) r.reason += ": " + w;
    return r;
  }
  Problem problem = trial.problem;
  executive::SimWorldAdapterOptions observe = trial.observe;
  StrategyOptions so = StrategyOptionsOf(strategy, options);
  if (strategy == Strategy::kOracle) {
    const auto it = std::find_if(problem.candidates.begin(), problem.candidates.end(),
                                 [&](const Mechanism& m) { return m.name == trial.true_candidate; });
    if (trial.true_candidate.empty() || it == problem.candidates.end()) {
      // No candidate is the truth: the oracle plans with the world's own
      // mechanism over the world's own vertices.
      problem = TruthProblem(trial.world);
      problem.actions.sphere_samples = trial.problem.actions.sphere_samples;
      problem.actions.step = trial.problem.actions.step;
      observe = executive::WorldVertexNames(trial.world);
      so.oracle_candidate = 0;
    } else {
      so.oracle_candidate = static_cast<int>(it - problem.candidates.begin());
    }
  }

  problem.options.sim = options.sim;

  simworld::SimWorld world(trial.world);
  executive::SimWorldAdapter adapter(world, observe);
  executive::InProcessPlanner in_process;
  const std::unique_ptr<executive::Planner> timed = MakeThreadCpuTimedPlanner(in_process);
  executive::Planner& inner = planner != nullptr ? *planner : *timed;
  const std::unique_ptr<executive::Planner> strategy_planner = MakeStrategyPlanner(strategy, inner, so);

  executive::ExecutiveOptions exec = options.executive;
  exec.request_id = Format("{}-{}-{}", trial.object, trial.trial, ToString(strategy));
  std::optional<reach::ArmReachability> arm;
  std::optional<reach::OffsetReachability> hand;
  if (!options.robot_urdf.empty()) {
    reach::IkOptions ik;
    // The simulated hand holds the grasp point with a spring and lets the
    // handle turn in it (docs/executive.md, "Reachability").
    ik.orientation = reach::OrientationMode::kPositionOnly;
    arm.emplace(reach::ArmModel::Load(options.robot_urdf, reach::kPr2ArmBaseLink, reach::kPr2ArmTipLink,
                                      reach::CalcTorsoPose(reach::DefaultPr2Stance())),
                ik);
    hand.emplace(*arm, executive::HandInGraspFrame(adapter.options()));
    exec.reachability = &*hand;
  }
  executive::EpisodeResult r = executive::RunEpisode(problem, adapter, *strategy_planner, exec);
  r.true_candidate = trial.true_candidate.empty() && strategy == Strategy::kOracle ? problem.candidates[0].name
                                                                                    : trial.true_candidate;
  return r;
}

std::vector<ModelRow> RunModelEpisodes(const Trial& trial, Strategy strategy, const StudyOptions& options,
                                       executive::Planner* planner) {
  const Problem& problem = trial.problem;
  const std::size_t n = problem.candidates.size();
  std::vector<double> prior = problem.belief;
  if (prior.empty()) prior.assign(n, n > 0 ? 1.0 / static_cast<double>(n) : 0.0);
  const std::string& hand = problem.actions.vertex.empty() ? problem.goal.vertex : problem.actions.vertex;
  // One deterministic episode of `s` with candidate c as the truth.
  auto run = [&](Strategy s, std::size_t c) {
    const Mechanism& truth = problem.candidates[c];
    executive::KinematicWorldOptions world_options;
    world_options.position_noise = 0.0;
    executive::KinematicWorld world(problem.vertices, truth, hand, world_options);
    StrategyOptions so = StrategyOptionsOf(s, options);
    if (s == Strategy::kOracle) so.oracle_candidate = static_cast<int>(c);
    executive::InProcessPlanner in_process;
    executive::Planner& inner = planner != nullptr ? *planner : in_process;
    const std::unique_ptr<executive::Planner> strategy_planner = MakeStrategyPlanner(s, inner, so);
    executive::ExecutiveOptions exec = options.executive;
    exec.request_id = Format("{}-{}-{}-model-{}", trial.object, trial.trial, ToString(s), truth.name);
    exec.reachability = nullptr;
    return executive::RunEpisode(problem, world, *strategy_planner, exec);
  };
  std::vector<ModelRow> rows;
  for (std::size_t c = 0; c < n; ++c) {
    const Mechanism& truth = problem.candidates[c];
    const executive::EpisodeResult r = run(strategy, c);
    // CANNOT_OPEN is right when the goal cannot be reached under the truth
    // (a lock, a hinge through the handle): when the oracle, planning for
    // that candidate alone, stops so too.
    bool success = r.success;
    if (!success && r.stop == executive::StopReason::kCannotOpen) {
      success = strategy == Strategy::kOracle || run(Strategy::kOracle, c).stop == executive::StopReason::kCannotOpen;
    }
    ModelRow row;
    row.object = trial.object;
    row.trial = trial.trial;
    row.strategy = ToString(strategy);
    row.candidate = truth.name;
    row.prior = prior[c];
    row.truth = truth.name == trial.true_candidate;
    row.success = success;
    row.reason = r.reason;
    if (!r.plans.empty()) row.plan_expected_cost = r.plans[0].expected_cost;
    row.actions = r.actions;
    row.replans = r.replans;
    rows.push_back(std::move(row));
  }
  return rows;
}

EpisodeRow MakeEpisodeRow(const Trial& trial, Strategy strategy, const executive::EpisodeResult& result) {
  EpisodeRow row;
  row.object = trial.object;
  row.trial = trial.trial;
  row.strategy = ToString(strategy);
  row.success = StudySuccess(trial, result);
  row.reason = result.reason;
  row.actions = result.actions;
  row.replans = result.replans;
  for (const auto& [name, p] : result.final_belief) {
    if (!result.true_candidate.empty() && name == result.true_candidate) row.final_belief_truth = p;
  }
  return row;
}

std::vector<PlanRow> MakePlanRows(const Trial& trial, Strategy strategy, const executive::EpisodeResult& result) {
  std::vector<PlanRow> rows;
  for (std::size_t k = 0; k < result.plans.size(); ++k) {
    const executive::PlanRecord& p = result.plans[k];
    rows.push_back({trial.object, trial.trial, ToString(strategy), static_cast<int>(k), p.planning_ms, p.expansions,
                    p.sim_calls, p.solution_size});
  }
  return rows;
}

StudyResult RunStudy(const StudyOptions& options) {
  if (options.objects.empty()) throw InvalidArgument("objects: empty (expected at least one object)");
  for (std::size_t i = 0; i < options.objects.size(); ++i) Entry(options.objects[i], Format("objects[{}]", i));
  if (options.trials < 1) throw InvalidArgument(Format("trials: {} (expected >= 1)", options.trials));
  if (options.strategies.empty()) throw InvalidArgument("strategies: empty (expected at least one strategy)");
  if (!options.world_episodes && !options.model) {
    throw InvalidArgument("world_episodes: false and model: false (expected at least one kind of episode)");
  }
  for (std::size_t i = 0; i < options.only_trials.size(); ++i) {
    const int k = options.only_trials[i];
    if (k < 0 || k >= options.trials) {
      throw InvalidArgument(Format("only_trials[{}]: {} (expected in [0, {}))", i, k, options.trials));
    }
  }
  auto selected = [&](int k) {
    return options.only_trials.empty() ||
           std::find(options.only_trials.begin(), options.only_trials.end(), k) != options.only_trials.end();
  };
  if (!(options.locked_prior >= 0.0 && options.locked_prior < 1.0)) {
    throw InvalidArgument(Format("locked_prior: {} (expected 0 <= p < 1)", options.locked_prior));
  }
  if (options.world_episodes && !HasSimulatorBackend(options.sim)) {
    throw InvalidArgument(Format("sim: {} (this backend is not registered in this process; expected KINEMATIC, or "
                                 "BULLET after bullet::RegisterBulletBackend)",
                                 SimBackendName(options.sim)));
  }
  executive::PerceiveOptions perceive;
  perceive.pipeline.locked_prior = options.locked_prior;
  int trials = 0;
  for (int k = 0; k < options.trials; ++k) trials += selected(k) ? 1 : 0;
  StudyResult out;
  const int total = static_cast<int>(options.objects.size() * options.strategies.size()) * trials;
  int done = 0;
  int successes = 0;
  for (const std::string& object : options.objects) {
    for (int k = 0; k < options.trials; ++k) {
      if (!selected(k)) continue;
      Trial trial = MakeTrial(object, options.seed, k, perceive);
      for (Strategy s : options.strategies) {
        if (options.world_episodes) {
          const executive::EpisodeResult r = RunTrialEpisode(trial, s, options, options.planner);
          if (options.episode_done) options.episode_done(trial, s, r);
          out.episodes.push_back(MakeEpisodeRow(trial, s, r));
          for (PlanRow& p : MakePlanRows(trial, s, r)) out.plans.push_back(std::move(p));
          successes += out.episodes.back().success ? 1 : 0;
        }
        if (options.model) {
          std::vector<ModelRow> rows = RunModelEpisodes(trial, s, options, options.planner);
          if (!options.world_episodes) {
            successes += std::all_of(rows.begin(), rows.end(), [](const ModelRow& m) { return m.success; }) ? 1 : 0;
          }
          for (ModelRow& m : rows) out.model.push_back(std::move(m));
        }
        ++done;
        if (options.progress) options.progress(done, total, successes);
      }
      out.trials.push_back(std::move(trial));
      if (options.trial_done) options.trial_done(out);
    }
  }
  return out;
}

std::string EpisodesCsv(const std::vector<EpisodeRow>& rows) {
  std::string out = std::string(kEpisodesHeader) + "\n";
  for (const EpisodeRow& r : rows) {
    out += Format("{},{},{},{},{},{},{},{}\n", CsvField(r.object), r.trial, CsvField(r.strategy),
                  r.success ? "true" : "false", CsvField(r.reason), r.actions, r.replans,
                  r.final_belief_truth ? Number(*r.final_belief_truth, 6) : std::string());
  }
  return out;
}

std::string PlansCsv(const std::vector<PlanRow>& rows) {
  std::string out = std::string(kPlansHeader) + "\n";
  for (const PlanRow& r : rows) {
    out += Format("{},{},{},{},{},{},{},{}\n", CsvField(r.object), r.trial, CsvField(r.strategy), r.replan,
                  Number(r.planning_ms, 3), r.expansions, r.sim_calls, r.solution_size);
  }
  return out;
}

std::string ModelCsv(const std::vector<ModelRow>& rows) {
  std::string out = std::string(kModelHeader) + "\n";
  for (const ModelRow& r : rows) {
    out += Format("{},{},{},{},{},{},{},{},{},{},{}\n", CsvField(r.object), r.trial, CsvField(r.strategy),
                  CsvField(r.candidate), Number(r.prior, 6), r.truth ? "true" : "false", r.success ? "true" : "false",
                  CsvField(r.reason), r.actions, r.replans, Number(r.plan_expected_cost, 6));
  }
  return out;
}

std::vector<Summary> Summarise(const StudyResult& result) {
  std::vector<Summary> out;
  auto find = [&](const std::string& object, const std::string& strategy) -> Summary& {
    for (Summary& s : out) {
      if (s.object == object && s.strategy == strategy) return s;
    }
    out.push_back({object, strategy});
    return out.back();
  };
  std::map<std::pair<std::string, std::string>, std::vector<double>> actions, replans, ms, expansions;
  std::map<std::pair<std::string, std::string>, int> ok;
  for (const EpisodeRow& e : result.episodes) {
    Summary& s = find(e.object, e.strategy);
    ++s.episodes;
    const auto key = std::make_pair(e.object, e.strategy);
    if (e.success) {
      ++ok[key];
      actions[key].push_back(e.actions);
    }
    replans[key].push_back(e.replans);
  }
  for (const PlanRow& p : result.plans) {
    const auto key = std::make_pair(p.object, p.strategy);
    ms[key].push_back(p.planning_ms);
    expansions[key].push_back(static_cast<double>(p.expansions));
  }
  for (Summary& s : out) {
    const auto key = std::make_pair(s.object, s.strategy);
    s.success_rate = s.episodes > 0 ? static_cast<double>(ok[key]) / s.episodes : 0.0;
    s.mean_actions = Mean(actions[key]);
    s.p90_actions = Quantile(actions[key], 0.9);
    s.mean_replans = Mean(replans[key]);
    s.mean_planning_ms = Mean(ms[key]);
    s.p90_planning_ms = Quantile(ms[key], 0.9);
    s.mean_expansions = Mean(expansions[key]);
  }
  return out;
}

std::string SummaryMarkdown(const std::vector<Summary>& summary) {
  std::string out =
      "| object | strategy | episodes | success | actions (mean) | actions (p90) | replans (mean) | planning ms per "
      "plan (mean) | planning ms (p90) | expansions per plan (mean) |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Summary& s : summary) {
    out += Format("| {} | {} | {} | {}% | {} | {} | {} | {} | {} | {} |\n", s.object, s.strategy, s.episodes,
                  Number(100.0 * s.success_rate, 0), Number(s.mean_actions, 2), Number(s.p90_actions, 1),
                  Number(s.mean_replans, 2), Number(s.mean_planning_ms, 2), Number(s.p90_planning_ms, 2),
                  Number(s.mean_expansions, 0));
  }
  return out;
}

std::vector<Paired> SummarisePaired(const std::vector<EpisodeRow>& episodes, const std::string& baseline) {
  std::map<std::pair<std::string, int>, const EpisodeRow*> base;
  for (const EpisodeRow& e : episodes) {
    if (e.strategy == baseline) base[{e.object, e.trial}] = &e;
  }
  std::vector<Paired> out;
  std::map<std::pair<std::string, std::string>, std::array<std::vector<double>, 3>> values;  // strategy, baseline, diff
  for (const EpisodeRow& e : episodes) {
    if (e.strategy == baseline) continue;
    const auto it = base.find({e.object, e.trial});
    if (it == base.end()) continue;
    const auto key = std::make_pair(e.object, e.strategy);
    if (values.find(key) == values.end()) {
      Paired p;
      p.object = e.object;
      p.strategy = e.strategy;
      p.baseline = baseline;
      out.push_back(p);
    }
    std::array<std::vector<double>, 3>& v = values[key];
    if (!e.success || !it->second->success) continue;
    v[0].push_back(e.actions);
    v[1].push_back(it->second->actions);
    v[2].push_back(e.actions - it->second->actions);
  }
  for (Paired& p : out) {
    const std::array<std::vector<double>, 3>& v = values[{p.object, p.strategy}];
    p.trials = static_cast<int>(v[2].size());
    p.mean_actions = Mean(v[0]);
    p.se_actions = StandardError(v[0]);
    p.baseline_mean_actions = Mean(v[1]);
    p.baseline_se_actions = StandardError(v[1]);
    p.mean_difference = Mean(v[2]);
    p.se_difference = StandardError(v[2]);
    for (double d : v[2]) {
      if (d < 0) {
        ++p.fewer;
      } else if (d > 0) {
        ++p.more;
      } else {
        ++p.same;
      }
    }
  }
  return out;
}

std::string PairedMarkdown(const std::vector<Paired>& paired) {
  std::string out =
      "| object | strategy | vs | trials (both succeeded) | actions (mean ± s.e.) | vs's actions (mean ± s.e.) | "
      "difference (mean ± s.e.) | fewer | same | more |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Paired& p : paired) {
    out += Format("| {} | {} | {} | {} | {} ± {} | {} ± {} | {}{} ± {} | {} | {} | {} |\n", p.object, p.strategy,
                  p.baseline, p.trials, Number(p.mean_actions, 3), Number(p.se_actions, 3),
                  Number(p.baseline_mean_actions, 3), Number(p.baseline_se_actions, 3),
                  p.mean_difference > 0 ? "+" : "", Number(p.mean_difference, 3), Number(p.se_difference, 3), p.fewer,
                  p.same, p.more);
  }
  return out;
}

std::string ByTruthMarkdown(const StudyResult& result) {
  std::map<std::pair<std::string, int>, std::string> truth;
  for (const Trial& t : result.trials) {
    std::string name = t.true_candidate.empty() ? "(none)" : t.true_candidate;
    if (!t.world.truth.name.empty() && t.world.truth.name != name) name += " (" + t.world.truth.name + ")";
    truth[{t.object, t.trial}] = name;
  }
  // object -> truth -> strategy -> (episodes, successes, actions of the successes)
  std::vector<std::string> strategies;
  std::map<std::string, std::map<std::string, std::map<std::string, std::vector<double>>>> actions;
  std::map<std::string, std::map<std::string, std::map<std::string, int>>> episodes;
  for (const EpisodeRow& e : result.episodes) {
    const auto it = truth.find({e.object, e.trial});
    if (it == truth.end()) continue;
    if (std::find(strategies.begin(), strategies.end(), e.strategy) == strategies.end()) {
      strategies.push_back(e.strategy);
    }
    ++episodes[e.object][it->second][e.strategy];
    if (e.success) actions[e.object][it->second][e.strategy].push_back(e.actions);
  }
  std::string out = "| object | true candidate (truth) | trials |";
  for (const std::string& s : strategies) out += " " + s + " |";
  out += "\n|---|---|---|";
  for (std::size_t k = 0; k < strategies.size(); ++k) out += "---|";
  out += "\n";
  for (const auto& [object, truths] : episodes) {
    for (const auto& [name, by_strategy] : truths) {
      int trials = 0;
      for (const auto& [s, count] : by_strategy) trials = std::max(trials, count);
      out += Format("| {} | {} | {} |", object, name, trials);
      for (const std::string& s : strategies) {
        const auto found = by_strategy.find(s);
        if (found == by_strategy.end()) {
          out += " |";
          continue;
        }
        const std::vector<double>& a = actions[object][name][s];
        out += Format(" {} ({} of {}) |", a.empty() ? std::string("-") : Number(Mean(a), 2), a.size(), found->second);
      }
      out += "\n";
    }
  }
  return out;
}

std::vector<ModelSummary> SummariseModel(const std::vector<ModelRow>& rows) {
  std::vector<ModelSummary> out;
  // (object, strategy) -> trial -> (Σ prior × actions, Σ prior × success, Σ prior, truth's actions)
  struct PerTrial {
    double actions = 0.0, success = 0.0, prior = 0.0, plan_cost = 0.0;
    std::optional<int> truth_actions;
  };
  std::map<std::pair<std::string, std::string>, std::map<int, PerTrial>> trials;
  for (const ModelRow& r : rows) {
    const auto key = std::make_pair(r.object, r.strategy);
    if (trials.find(key) == trials.end()) out.push_back({r.object, r.strategy});
    PerTrial& t = trials[key][r.trial];
    t.actions += r.prior * r.actions;
    t.success += r.prior * (r.success ? 1.0 : 0.0);
    t.prior += r.prior;
    t.plan_cost += r.prior * r.plan_expected_cost;
    if (r.truth) t.truth_actions = r.actions;
  }
  for (ModelSummary& s : out) {
    std::vector<double> expected, success, truth, plan_cost;
    for (const auto& [k, t] : trials[{s.object, s.strategy}]) {
      plan_cost.push_back(t.prior > 0.0 ? t.plan_cost / t.prior : 0.0);
      expected.push_back(t.prior > 0.0 ? t.actions / t.prior : 0.0);
      success.push_back(t.prior > 0.0 ? t.success / t.prior : 0.0);
      if (t.truth_actions) truth.push_back(*t.truth_actions);
    }
    s.trials = static_cast<int>(expected.size());
    s.expected_actions = Mean(expected);
    s.se_expected_actions = StandardError(expected);
    s.expected_success = Mean(success);
    s.truth_actions = Mean(truth);
    s.plan_expected_cost = Mean(plan_cost);
  }
  return out;
}

std::string ModelMarkdown(const std::vector<ModelSummary>& summary) {
  std::string out =
      "| object | strategy | trials | expected actions under the prior, model (mean ± s.e. over trials) | expected "
      "success under the prior, model | actions on the trials' truths, model (mean) | first plan's expected cost "
      "(prior-weighted, mean) |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const ModelSummary& s : summary) {
    out += Format("| {} | {} | {} | {} ± {} | {}% | {} | {} |\n", s.object, s.strategy, s.trials,
                  Number(s.expected_actions, 3), Number(s.se_expected_actions, 3), Number(100.0 * s.expected_success, 1),
                  Number(s.truth_actions, 2), Number(s.plan_expected_cost, 3));
  }
  return out;
}

namespace {

/// The fields of one RFC 4180 line (quoted fields may hold commas and "").
std::vector<std::string> CsvFields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

/// The data rows of `csv` (after the header, which must be `header`), each
/// with exactly `fields` fields.
std::vector<std::vector<std::string>> CsvRows(const std::string& csv, const std::string& path, const char* header,
                                              std::size_t fields) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  if (line != header) throw InvalidArgument(Format("{}: line 1: header '{}' (expected '{}')", path, line, header));
  std::vector<std::vector<std::string>> rows;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    std::vector<std::string> f = CsvFields(line);
    if (f.size() != fields) {
      throw InvalidArgument(Format("{}: line {}: {} fields (expected {})", path, n, f.size(), fields));
    }
    rows.push_back(std::move(f));
  }
  return rows;
}

/// One data row of a CSV file being parsed, with what its errors name: the
/// file, the row (1 = the first after the header) and the column.
struct CsvRecord {
  const std::string& path;
  std::size_t row = 0;  ///< 0-based index among the data rows
  const std::vector<std::string>& columns;
  std::vector<std::string> fields;

  const std::string& Text(std::size_t k) const { return fields[k]; }
  double Number(std::size_t k) const {
    try {
      std::size_t used = 0;
      const double v = std::stod(fields[k], &used);
      if (used == fields[k].size()) return v;
    } catch (const std::exception&) {
    }
    throw InvalidArgument(
        Format("{}: row {}: {}: '{}' (expected a number)", path, row + 1, columns[k], fields[k]));
  }
  bool Bool(std::size_t k) const {
    if (fields[k] != "true" && fields[k] != "false") {
      throw InvalidArgument(
          Format("{}: row {}: {}: '{}' (expected true or false)", path, row + 1, columns[k], fields[k]));
    }
    return fields[k] == "true";
  }
};

/// The rows of `csv` whose header must be `header`, each made by `make`
/// from its CsvRecord.
template <class Row, class Make>
std::vector<Row> ParseCsv(const std::string& csv, const std::string& path, const char* header, Make make) {
  const std::vector<std::string> columns = CsvFields(header);
  std::vector<std::vector<std::string>> rows = CsvRows(csv, path, header, columns.size());
  std::vector<Row> out;
  for (std::size_t i = 0; i < rows.size(); ++i) out.push_back(make(CsvRecord{path, i, columns, std::move(rows[i])}));
  return out;
}

}  // namespace

std::vector<EpisodeRow> ParseEpisodesCsv(const std::string& csv, const std::string& path) {
  return ParseCsv<EpisodeRow>(csv, path, kEpisodesHeader, [](const CsvRecord& f) {
    EpisodeRow r;
    r.object = f.Text(0);
    r.trial = static_cast<int>(f.Number(1));
    r.strategy = f.Text(2);
    r.success = f.Bool(3);
    r.reason = f.Text(4);
    r.actions = static_cast<int>(f.Number(5));
    r.replans = static_cast<int>(f.Number(6));
    if (!f.Text(7).empty()) r.final_belief_truth = f.Number(7);
    return r;
  });
}

std::vector<PlanRow> ParsePlansCsv(const std::string& csv, const std::string& path) {
  return ParseCsv<PlanRow>(csv, path, kPlansHeader, [](const CsvRecord& f) {
    PlanRow r;
    r.object = f.Text(0);
    r.trial = static_cast<int>(f.Number(1));
    r.strategy = f.Text(2);
    r.replan = static_cast<int>(f.Number(3));
    r.planning_ms = f.Number(4);
    r.expansions = static_cast<std::uint64_t>(f.Number(5));
    r.sim_calls = static_cast<std::uint64_t>(f.Number(6));
    r.solution_size = static_cast<std::uint32_t>(f.Number(7));
    return r;
  });
}

std::vector<Trial> ParseTrialsCsv(const std::string& csv, const std::string& path) {
  return ParseCsv<Trial>(csv, path, kTrialsHeader, [](const CsvRecord& f) {
    Trial t;
    t.object = f.Text(0);
    t.trial = static_cast<int>(f.Number(1));
    t.seed = static_cast<std::uint64_t>(f.Number(2));
    t.world.truth.name = f.Text(3);
    t.true_candidate = f.Text(5);
    t.openable = t.true_candidate != "locked";
    return t;
  });
}

void WriteStudy(const StudyResult& result, const std::string& dir) {
  WriteStudyRecords(result, dir);
  executive::WriteSvgAndPng(RenderFig6Svg(result), dir + "/fig6.svg", dir + "/fig6.png");
  executive::WriteSvgAndPng(RenderActionsSvg(result), dir + "/actions.svg", dir + "/actions.png");
  executive::WriteSvgAndPng(RenderSuccessSvg(result), dir + "/success.svg", dir + "/success.png");
}

void WriteStudyRecords(const StudyResult& result, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(Format("{}: cannot create: {}", dir, ec.message()));
  WriteFile(dir + "/episodes.csv", EpisodesCsv(result.episodes));
  WriteFile(dir + "/plans.csv", PlansCsv(result.plans));
  std::string trials = std::string(kTrialsHeader) + "\n";
  for (const Trial& t : result.trials) {
    trials += Format("{},{},{},{},{},{}\n", t.object, t.trial, t.seed, CsvField(t.world.truth.name),
                     "perceived", CsvField(t.true_candidate));
  }
  if (!result.trials.empty()) WriteFile(dir + "/trials.csv", trials);
  WriteFile(dir + "/summary.md", SummaryMarkdown(Summarise(result)));
  const std::vector<Paired> paired = SummarisePaired(result.episodes, ToString(Strategy::kGkplan));
  if (!paired.empty()) WriteFile(dir + "/paired.md", PairedMarkdown(paired));
  if (!result.trials.empty()) WriteFile(dir + "/by-truth.md", ByTruthMarkdown(result));
  if (!result.model.empty()) {
    WriteFile(dir + "/model.csv", ModelCsv(result.model));
    WriteFile(dir + "/model.md", ModelMarkdown(SummariseModel(result.model)));
  }
}

}  // namespace gkplan::study
