// SPDX-License-Identifier: Apache-2.0
// The efficiency study of the paper's §V-C (docs/study.md): whole episodes of
// Algorithm 3 on the simulated world (the Bullet truth, the synthetic camera,
// the real perception), one true mechanism per trial drawn from the seed, each
// strategy of strategies.h on the same trials; the records of every plan and
// episode, their CSV files, the per-strategy summary and the figures.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/scenarios/world.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/sim_world.h"
#include "robot_bridge/study/strategies.h"

namespace gkplan::study {

/// The objects the study knows: cabinet, drawer, latched-door, fridge,
/// maybe-locked (the bundled scenario maybe-locked-cabinet).
std::vector<std::string> StudyObjects();

/// The bundled scenario of a study object.
/// @throws InvalidArgument naming `path`, the value and the known objects.
std::string ScenarioOf(const std::string& object, const std::string& path);

/// The seed of trial `trial` of a study run with `seed` (a SplitMix64 mix of
/// both): it draws the scenario (hinge side, markers) and the camera noise.
std::uint64_t TrialSeed(std::uint64_t seed, int trial);

/// One trial: the world and the problem every strategy starts from.
struct Trial {
  std::string object;
  int trial = 0;
  std::uint64_t seed = 0;
  WorldSpec world;
  /// Perceived from frame 0 (PerceiveProblem), as the robot would: the
  /// axes of the rectangles, their latched variants when the grasp is on a
  /// lever, and the all-rigid "locked" candidate.
  Problem problem;
  /// How the executive observes the world for `problem` (vertex names, X_EG).
  executive::SimWorldAdapterOptions observe;
  /// The candidate of `problem` that is the world's truth; empty when none
  /// is (the oracle then plans with the world's own truth, TruthProblem).
  std::string true_candidate;
  bool openable = true;  ///< false when the truth is locked: success is then CANNOT_OPEN
  std::vector<std::string> warnings;  ///< perception's, when it found no candidate
};

/// The trial `trial` of `object` with `seed`: the scenario of TrialSeed, its
/// world (MakeWorld) with camera noise seeded the same, and the problem
/// perceived from its frame 0 with `perceive` (perception's defaults: the
/// `locked` candidate at 0.1); the true candidate by
/// executive::TrueCandidate, else executive::TrueCandidateByAxis.
/// @throws InvalidArgument for an unknown object, or from the pipeline's
///   options (e.g. `locked_prior` outside [0, 1)).
Trial MakeTrial(const std::string& object, std::uint64_t seed, int trial,
                const executive::PerceiveOptions& perceive = {});

struct PlanRow {
  std::string object;
  int trial = 0;
  std::string strategy;
  int replan = 0;  ///< 0 = the episode's first plan
  /// [ms] In-process: the CPU time of the thread that planned
  /// (MakeThreadCpuTimedPlanner); with a remote planner the server's
  /// reported planning time (its wall clock). identify-first's entropy
  /// steps add their CPU time in this process.
  double planning_ms = 0.0;
  std::uint64_t expansions = 0;
  std::uint64_t sim_calls = 0;
  std::uint32_t solution_size = 0;
};

struct EpisodeRow {
  std::string object;
  int trial = 0;
  std::string strategy;
  bool success = false;
  std::string reason;
  int actions = 0;
  int replans = 0;
  /// The final belief in the true candidate; empty when no candidate is.
  std::optional<double> final_belief_truth;
};

struct StudyResult;

struct StudyOptions {
  std::vector<std::string> objects;
  int trials = 25;
  std::uint64_t seed = 1;
  std::vector<Strategy> strategies = AllStrategies();
  /// Expansions per plan of gkplan, most-likely, identify-first and oracle.
  std::uint64_t max_expansions = 20000;
  /// Expansions per plan of value iteration, which enumerates every
  /// reachable belief state.
  std::uint64_t vi_max_expansions = 200000;
  /// The PR2 arm checks every commanded pose (docs/executive.md); empty =
  /// every pose reachable.
  std::string robot_urdf;
  executive::ExecutiveOptions executive;
  /// Where plans and belief updates go; nullptr = in this process, each
  /// plan timed in its thread's CPU time.
  executive::Planner* planner = nullptr;
  /// Called after every episode with the episodes done, the total and the
  /// successes so far (for a progress bar). With only model episodes, an
  /// "episode" is a trial's model episodes of one strategy, a success that
  /// all of them succeeded.
  std::function<void(int done, int total, int successes)> progress;
  /// Called after every trial (all its strategies' episodes) with the
  /// records so far, e.g. to write them (WriteStudyRecords), so that an
  /// interrupted run keeps what it did.
  std::function<void(const StudyResult& so_far)> trial_done;
  /// Called after every episode with its trial, strategy and whole record
  /// (e.g. to write its episode.json); may be empty.
  std::function<void(const Trial& trial, Strategy strategy, const executive::EpisodeResult& result)> episode_done;
  /// Only these trial numbers (each in [0, trials)); empty = every trial.
  std::vector<int> only_trials;
  /// Perception's prior on the all-rigid `locked` candidate
  /// (perception::PipelineOptions::locked_prior), in [0, 1); the other
  /// candidates share the rest. It is the prior every strategy plans with,
  /// not how the trials' truths are drawn (that is the scenario's, see
  /// docs/study.md "How the truths are drawn").
  double locked_prior = perception::PipelineOptions{}.locked_prior;
  /// Also run the model episodes of every trial and strategy
  /// (RunModelEpisodes): the expected actions under the prior the planner
  /// plans with, in the planner's own model of the world.
  bool model = false;
  /// Run the episodes on the simulated world (false: only the model
  /// episodes, which then must be on).
  bool world_episodes = true;
  /// The SIM backend of every plan and belief update of the episodes on the
  /// simulated world (each problem's `options.sim`, every strategy's, the
  /// identify-first entropies' too). BULLET settles each candidate under the
  /// simulated world's compliant hand (docs/worlds.md, "The physics model");
  /// it must be registered in this process (bullet::RegisterBulletBackend).
  /// The model episodes keep the kinematic SIM: their world is the
  /// kinematic model itself.
  SimBackend sim = SimBackend::kKinematic;
};

/// One model episode (RunModelEpisodes): a candidate of a trial's perceived
/// problem taken as the truth.
struct ModelRow {
  std::string object;
  int trial = 0;
  std::string strategy;
  std::string candidate;
  double prior = 0.0;  ///< the candidate's probability in the problem's belief
  bool truth = false;  ///< the candidate is the trial's true candidate
  /// The goal reached; or CANNOT_OPEN where the goal cannot be reached under
  /// the candidate (the oracle's model episode for it stops so too: a lock,
  /// a hinge through the handle).
  bool success = false;
  std::string reason;  ///< the episode's stop reason, as EpisodeRow::reason
  int actions = 0;
  int replans = 0;
  /// The expected cost of the episode's first plan, the planner's own
  /// figure (PlanResponse expected cost: per_action = 1 per action, plus
  /// dead_end_cost × the belief in reaching a dead end); the same for every
  /// candidate of a trial, as the first plan is made before anything is seen.
  double plan_expected_cost = 0.0;
};

struct StudyResult {
  std::vector<EpisodeRow> episodes;
  std::vector<PlanRow> plans;
  std::vector<Trial> trials;
  std::vector<ModelRow> model;  ///< when StudyOptions::model
};

/// Runs every trial of every object with every strategy.
/// @throws InvalidArgument for an unknown object, trials < 1, no strategy,
///   a locked_prior outside [0, 1), or neither world nor model episodes.
StudyResult RunStudy(const StudyOptions& options);

/// One episode of `strategy` on `trial`, on a fresh simulated world.
/// `planner` = nullptr: in this process.
executive::EpisodeResult RunTrialEpisode(const Trial& trial, Strategy strategy, const StudyOptions& options,
                                         executive::Planner* planner);

/// The model episodes of `strategy` on `trial`: for each candidate of the
/// trial's perceived problem, one episode in which that candidate is the
/// truth and the world is the planner's own model of it — core's kinematic
/// SIM of the candidate over the perceived vertices
/// (executive::KinematicWorld), no camera noise, no reach check — from the
/// same problem and prior. Such an episode is deterministic, so the rows,
/// weighted by `prior`, give the strategy's exact expected number of actions
/// under the prior in the model; the study's episodes on the simulated
/// world differ from it by what the model does not capture (the compliant
/// hand's lag, perception's error, the camera noise). The oracle plans for
/// the candidate that is the truth. `planner` = nullptr: in this process.
std::vector<ModelRow> RunModelEpisodes(const Trial& trial, Strategy strategy, const StudyOptions& options,
                                       executive::Planner* planner);

/// Success as the study counts it: the goal reached, or, for a locked truth,
/// the episode stopped with CANNOT_OPEN.
bool StudySuccess(const Trial& trial, const executive::EpisodeResult& result);

/// The rows of one episode.
EpisodeRow MakeEpisodeRow(const Trial& trial, Strategy strategy, const executive::EpisodeResult& result);
std::vector<PlanRow> MakePlanRows(const Trial& trial, Strategy strategy, const executive::EpisodeResult& result);

inline constexpr char kEpisodesHeader[] = "object,trial,strategy,success,reason,actions,replans,final_belief_truth";
inline constexpr char kPlansHeader[] = "object,trial,strategy,replan,planning_ms,expansions,sim_calls,solution_size";
inline constexpr char kTrialsHeader[] = "object,trial,seed,truth,candidates,true_candidate";
inline constexpr char kModelHeader[] = "object,trial,strategy,candidate,prior,truth,success,reason,actions,replans,plan_expected_cost";

/// episodes.csv and plans.csv (RFC 4180: a field with a comma or a quote is
/// quoted, its quotes doubled), the headers above.
std::string EpisodesCsv(const std::vector<EpisodeRow>& rows);
std::string PlansCsv(const std::vector<PlanRow>& rows);
std::string ModelCsv(const std::vector<ModelRow>& rows);

/// Per object and strategy, the numbers of docs/study.md's tables.
struct Summary {
  std::string object;
  std::string strategy;
  int episodes = 0;
  double success_rate = 0.0;    ///< in [0, 1]
  double mean_actions = 0.0;    ///< over the successful episodes
  double p90_actions = 0.0;     ///< over the successful episodes (linear interpolation)
  double mean_replans = 0.0;    ///< over every episode
  double mean_planning_ms = 0.0;  ///< per plan
  double p90_planning_ms = 0.0;   ///< per plan
  double mean_expansions = 0.0;   ///< per plan
};
std::vector<Summary> Summarise(const StudyResult& result);

/// The summary as a Markdown table, one row per object and strategy.
std::string SummaryMarkdown(const std::vector<Summary>& summary);

/// Each strategy against a baseline on the same trials: the trials both
/// succeeded in, and over them the mean actions of each (± the standard
/// error of the mean) and of the difference strategy − baseline, trial by
/// trial (a paired comparison), with the trials it took fewer, as many and
/// more actions on.
struct Paired {
  std::string object;
  std::string strategy;
  std::string baseline;
  int trials = 0;  ///< both succeeded
  double mean_actions = 0.0;
  double se_actions = 0.0;
  double baseline_mean_actions = 0.0;
  double baseline_se_actions = 0.0;
  double mean_difference = 0.0;  ///< strategy − baseline
  double se_difference = 0.0;
  int fewer = 0;
  int same = 0;
  int more = 0;
};
/// One row per object and strategy other than `baseline` that ran beside it.
std::vector<Paired> SummarisePaired(const std::vector<EpisodeRow>& episodes, const std::string& baseline);
std::string PairedMarkdown(const std::vector<Paired>& paired);

/// Mean actions per object, true candidate and strategy, over the episodes
/// that succeeded (the trials' true candidates from `result.trials`, with the
/// world's truth in brackets when its name differs), and how many succeeded.
std::string ByTruthMarkdown(const StudyResult& result);

/// Per object and strategy, the model episodes (RunModelEpisodes) summed
/// up: each trial's expected actions and success under its prior
/// (Σ prior × actions over its candidates), their mean over the trials and
/// its standard error, and the mean model actions on the trials' true
/// candidates (the model's counterpart of Summary::mean_actions).
struct ModelSummary {
  std::string object;
  std::string strategy;
  int trials = 0;
  double expected_actions = 0.0;
  double se_expected_actions = 0.0;
  double expected_success = 0.0;  ///< in [0, 1]
  double truth_actions = 0.0;
  /// Mean over the trials of Σ prior × ModelRow::plan_expected_cost: for
  /// gkplan and value iteration the first plan's expected cost (the same on
  /// every candidate); for the oracle its plans' for each candidate, weighted;
  /// most-likely's first plan is for one candidate, identify-first's first
  /// step has no cost (0).
  double plan_expected_cost = 0.0;
};
std::vector<ModelSummary> SummariseModel(const std::vector<ModelRow>& rows);
std::string ModelMarkdown(const std::vector<ModelSummary>& summary);

/// The figures, SVG. fig6: mean planning time and expansions per plan (±1
/// standard deviation) against the replan number, one series per object for
/// gkplan (and value iteration, dashed, when it ran); actions: mean actions
/// to success per strategy and object (±1 s.d.); success: the success rate
/// per strategy and object.
std::string RenderFig6Svg(const StudyResult& result);
std::string RenderActionsSvg(const StudyResult& result);
std::string RenderSuccessSvg(const StudyResult& result);

/// The rows of `csv` as written by EpisodesCsv / PlansCsv; `path` names the
/// file in errors.
/// @throws InvalidArgument naming the file and line when the header is not
///   the documented one or a row has the wrong number of fields or a bad number.
std::vector<EpisodeRow> ParseEpisodesCsv(const std::string& csv, const std::string& path);
std::vector<PlanRow> ParsePlansCsv(const std::string& csv, const std::string& path);
/// The trials of a trials.csv (kTrialsHeader) as far as it records them:
/// object, trial, seed, the truth's name (world.truth.name) and the true
/// candidate; no world, no problem.
std::vector<Trial> ParseTrialsCsv(const std::string& csv, const std::string& path);

/// Writes DIR/episodes.csv, DIR/plans.csv, DIR/trials.csv (when `result`
/// has trials), DIR/summary.md, DIR/paired.md (when gkplan ran beside
/// another strategy: each against gkplan), DIR/by-truth.md (when `result`
/// has trials), DIR/model.csv and DIR/model.md (when it has model rows) and
/// the figures DIR/{fig6,actions,success}.{svg,png}.
/// @throws std::runtime_error naming the file that cannot be written.
void WriteStudy(const StudyResult& result, const std::string& dir);

/// WriteStudy without the figures: the CSV files and the Markdown tables only.
/// @throws std::runtime_error naming the file that cannot be written.
void WriteStudyRecords(const StudyResult& result, const std::string& dir);

}  // namespace gkplan::study
