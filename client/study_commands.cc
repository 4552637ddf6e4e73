// SPDX-License-Identifier: Apache-2.0
// `gkplan study`: the efficiency study of the paper's §V-C (docs/study.md).
// Whole episodes on the simulated world, every strategy on the same trials,
// in this process (the planner in-process or behind --server); --stack runs
// gkplan's episodes as `gkplan episode` runs them, the real processes over DDS.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "client/study.h"

#include "client/cli.h"
#include "core/util/format.h"
#include "gkplan/v1/episode.pb.h"
#include "proto/convert/world.h"
#include "robot_bridge/executive/episode_json.h"
#include "robot_bridge/executive/remote_planner.h"
#include "robot_bridge/study/study.h"

extern char** environ;

namespace gkplan::client {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct StudyArgs {
  std::vector<std::string> objects;
  int trials = 25;
  std::uint64_t seed = 1;
  std::vector<std::string> strategies;
  std::string out = "study";
  std::uint64_t max_expansions = 20000;
  std::uint64_t vi_max_expansions = 200000;
  std::string robot_urdf;
  bool no_arm = false;
  bool stack = false;
  bool quiet = false;
  std::vector<std::string> from;
  std::vector<int> only_trials;
  bool episodes_json = false;
  bool model = false;
  bool model_only = false;
  double locked_prior = perception::PipelineOptions{}.locked_prior;
  bool plan_requests = false;
  double initial_goal_margin = executive::ExecutiveOptions{}.initial_goal_margin;
  std::string sim = "kinematic";
};

/// Passes every call to `inner` and writes each Plan request first as
/// DIR/<request_id>.request.json (the request half of a `gkplan record`
/// pair), so that a study's plans can be replayed and benchmarked one by one.
class RequestWritingPlanner final : public executive::Planner {
 public:
  RequestWritingPlanner(executive::Planner& inner, std::string dir) : inner_(inner), dir_(std::move(dir)) {}
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    WriteOutput(Format("{}/{}.request.json", dir_, request.request_id()), convert::ToJson(request) + "\n");
    return inner_.Plan(request, response);
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    return inner_.UpdateBelief(request, response);
  }

 private:
  executive::Planner& inner_;
  std::string dir_;
};

fs::path SelfExe() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : self;
}

std::string Duration(double s) {
  if (!(s >= 0.0)) return "?";
  const int t = static_cast<int>(s + 0.5);
  return t >= 60 ? Format("{}m{}{}s", t / 60, t % 60 < 10 ? "0" : "", t % 60) : Format("{}s", t);
}

/// "[#######.......]  12/50 episodes, 11 succeeded, 1m20s left" on stderr.
class ProgressBar {
 public:
  explicit ProgressBar(bool quiet) : quiet_(quiet), start_(Clock::now()) {}
  void Update(int done, int total, int successes) {
    if (quiet_) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double left = done > 0 ? elapsed / done * (total - done) : -1.0;
    constexpr int kWidth = 30;
    const int filled = total > 0 ? kWidth * done / total : kWidth;
    std::fprintf(stderr, "\r[%s%s] %d/%d episodes, %d succeeded, %s left   ", std::string(filled, '#').c_str(),
                 std::string(kWidth - filled, '.').c_str(), done, total, successes, Duration(left).c_str());
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  bool quiet_;
  Clock::time_point start_;
};

/// gkplan's episode of `trial` through `gkplan episode --world` (every
/// process over DDS); its episode.json read back.
executive::EpisodeResult RunStackEpisode(const study::Trial& trial, const std::string& dir, const CliContext& ctx,
                                         const std::string& robot_urdf, double initial_goal_margin) {
  const std::string report = Format("{}/stack/{}-{}", dir, trial.object, trial.trial);
  std::error_code ec;
  fs::create_directories(report, ec);
  if (ec) throw CliError(kExitBadInput, Format("--out: {}: cannot create: {}", report, ec.message()));
  const std::string world_file = report + "/trial-world.json";
  WriteOutput(world_file, convert::ToJson(convert::WorldToProto(trial.world)));
  std::vector<std::string> argv = {SelfExe().string(), "episode", "--world", world_file, "--report", report};
  for (const std::string& s : ctx.backend.servers) argv.insert(argv.end(), {"--server", s});
  argv.insert(argv.end(), {"--initial-goal-margin", Format("{}", initial_goal_margin)});
  if (robot_urdf.empty()) {
    argv.push_back("--no-arm");
  } else {
    argv.insert(argv.end(), {"--robot-urdf", robot_urdf});
  }
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  const std::string log = report + "/episode.log";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  executive::EpisodeResult r;
  if (rc != 0) {
    r.stop = executive::StopReason::kWorldError;
    r.reason = Format("gkplan episode could not be started: {}", std::strerror(rc));
    return r;
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  const std::string json = report + "/episode.json";
  if (!fs::exists(json)) {
    r.stop = executive::StopReason::kWorldError;
    r.reason = Format("gkplan episode exited with status {} and wrote no episode.json (see {})",
                      WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), log);
    return r;
  }
  v1::Episode episode;
  convert::ParseJson(ReadInput(json), &episode, json);
  return executive::EpisodeFromProto(episode, json);
}

/// --from: the records of earlier runs, together, drawn again into --out.
void RenderFrom(const StudyArgs& a) {
  study::StudyResult result;
  for (const std::string& dir : a.from) {
    const std::string episodes = dir + "/episodes.csv";
    const std::string plans = dir + "/plans.csv";
    try {
      for (auto& r : study::ParseEpisodesCsv(ReadInput(episodes), episodes)) result.episodes.push_back(r);
      for (auto& r : study::ParsePlansCsv(ReadInput(plans), plans)) result.plans.push_back(r);
    } catch (const InvalidArgument& e) {
      throw CliError(kExitBadInput, Format("--from: {}", e.what()));
    } catch (const CliError& e) {
      throw CliError(kExitBadInput, Format("--from: {}", e.what()));
    }
    const std::string trials = dir + "/trials.csv";
    if (fs::exists(trials)) {
      try {
        for (auto& t : study::ParseTrialsCsv(ReadInput(trials), trials)) result.trials.push_back(std::move(t));
      } catch (const InvalidArgument& e) {
        throw CliError(kExitBadInput, Format("--from: {}", e.what()));
      }
    }
  }
  try {
    study::WriteStudy(result, a.out);
  } catch (const std::runtime_error& e) {
    throw CliError(kExitBadInput, Format("--out: {}", e.what()));
  }
  std::cout << study::SummaryMarkdown(study::Summarise(result));
}

void RunStudyCommand(const StudyArgs& a, CliContext& ctx) {
  if (!a.from.empty()) {
    RenderFrom(a);
    return;
  }
  if (a.objects.empty()) throw CliError(kExitBadInput, "--object: required (or --from DIR to draw earlier runs)");
  study::StudyOptions options;
  options.objects = a.objects;
  options.trials = a.trials;
  options.seed = a.seed;
  options.max_expansions = a.max_expansions;
  options.vi_max_expansions = a.vi_max_expansions;
  options.only_trials = a.only_trials;
  options.model = a.model || a.model_only;
  options.world_episodes = !a.model_only;
  if (!(a.locked_prior >= 0.0 && a.locked_prior < 1.0)) {
    throw CliError(kExitBadInput, Format("--locked-prior: {}: expected 0 <= p < 1", a.locked_prior));
  }
  if (a.stack && a.locked_prior != perception::PipelineOptions{}.locked_prior) {
    throw CliError(kExitBadInput, "--locked-prior: not with --stack (the perception node perceives there, with its "
                                  "own --locked-prior)");
  }
  options.locked_prior = a.locked_prior;
  if (!(a.initial_goal_margin >= 0.0 && std::isfinite(a.initial_goal_margin))) {
    throw CliError(kExitBadInput,
                   Format("--initial-goal-margin: {}: expected a finite distance >= 0 m", a.initial_goal_margin));
  }
  options.executive.initial_goal_margin = a.initial_goal_margin;
  if (a.sim == "kinematic") {
    options.sim = SimBackend::kKinematic;
  } else if (a.sim == "bullet") {
    options.sim = SimBackend::kBullet;
  } else {
    throw CliError(kExitBadInput, Format("--sim: {}: expected kinematic or bullet", a.sim));
  }
  if (a.stack && options.sim != SimBackend::kKinematic) {
    throw CliError(kExitBadInput, "--sim: not with --stack (the stack's bridge plans with the kinematic SIM)");
  }
  if (options.model && a.stack) {
    throw CliError(kExitBadInput, "--model, --model-only: run in this process; not with --stack");
  }
  for (int k : a.only_trials) {
    if (k < 0 || k >= a.trials) {
      throw CliError(kExitBadInput, Format("--only-trial: {}: expected a trial number in [0, {}) (--trials)", k,
                                           a.trials));
    }
  }
  if (a.episodes_json && !a.stack) {
    // Every episode's whole record, as `gkplan episode` writes it.
    options.episode_done = [&a](const study::Trial& trial, study::Strategy s, const executive::EpisodeResult& r) {
      const std::string dir = a.out + "/episodes";
      std::error_code ec;
      fs::create_directories(dir, ec);
      if (ec) throw CliError(kExitBadInput, Format("--out: {}: cannot create: {}", dir, ec.message()));
      WriteOutput(Format("{}/{}-{}-{}.json", dir, trial.object, trial.trial, study::ToString(s)),
                  executive::EpisodeToJson(r));
    };
  }
  if (!a.strategies.empty()) {
    options.strategies.clear();
    for (const std::string& s : a.strategies) options.strategies.push_back(study::ParseStrategy(s, "--strategies"));
  }
  for (const std::string& o : a.objects) study::ScenarioOf(o, "--object");
  if (a.trials < 1) throw CliError(kExitBadInput, Format("--trials: {}: expected >= 1", a.trials));
  if (!a.no_arm) {
    options.robot_urdf = a.robot_urdf.empty() ? FindRepoFile("deploy/robots/pr2_arm.urdf") : a.robot_urdf;
    if (options.robot_urdf.empty()) {
      throw CliError(kExitBadInput, "--robot-urdf: deploy/robots/pr2_arm.urdf not found next to the binary or in the "
                                    "source tree: give the file, or --no-arm");
    }
    if (!fs::exists(options.robot_urdf)) {
      throw CliError(kExitBadInput, Format("--robot-urdf: {}: no such file", options.robot_urdf));
    }
  }
  if (a.stack && (options.strategies.size() != 1 || options.strategies[0] != study::Strategy::kGkplan)) {
    if (!a.strategies.empty()) {
      throw CliError(kExitBadInput, "--stack: runs gkplan only (the bridge plans with LAO*): give --strategies gkplan "
                                    "or none");
    }
    options.strategies = {study::Strategy::kGkplan};
  }
  std::unique_ptr<executive::Planner> remote;
  if (!ctx.backend.servers.empty() && !a.stack) {
    executive::RemotePlannerOptions ro;
    ro.client.servers = ctx.backend.servers;
    ro.client.tls_ca = ctx.backend.tls_ca;
    ro.client.tls_cert = ctx.backend.tls_cert;
    ro.client.tls_key = ctx.backend.tls_key;
    if (!ctx.backend.token_file.empty()) {
      std::string token = ReadInput(ctx.backend.token_file);
      while (!token.empty() && (token.back() == '\n' || token.back() == '\r' || token.back() == ' ')) token.pop_back();
      ro.client.token = token;
    }
    ro.client.timeout = std::chrono::milliseconds(static_cast<long long>(ctx.backend.timeout_s * 1000.0));
    ro.client.cancel = &ctx.cancel;
    remote = executive::MakeRemotePlanner(ro);
    options.planner = remote.get();
  }
  executive::InProcessPlanner in_process;
  std::unique_ptr<executive::Planner> timed, writing;
  if (a.plan_requests && !a.stack) {
    const std::string dir = a.out + "/plans";
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw CliError(kExitBadInput, Format("--out: {}: cannot create: {}", dir, ec.message()));
    if (options.planner == nullptr) {
      // As RunStudy plans in process: each plan timed in its thread's CPU time.
      timed = study::MakeThreadCpuTimedPlanner(in_process);
      options.planner = timed.get();
    }
    writing = std::make_unique<RequestWritingPlanner>(*options.planner, dir);
    options.planner = writing.get();
  }

  ProgressBar bar(a.quiet);
  study::StudyResult result;
  const Clock::time_point start = Clock::now();
  if (!a.stack) {
    options.progress = [&](int done, int total, int successes) { bar.Update(done, total, successes); };
    // The records so far after every trial: an interrupted run keeps them.
    options.trial_done = [&](const study::StudyResult& so_far) {
      try {
        study::WriteStudyRecords(so_far, a.out);
      } catch (const std::runtime_error& e) {
        throw CliError(kExitBadInput, Format("--out: {}", e.what()));
      }
    };
    result = study::RunStudy(options);
  } else {
    const int total = static_cast<int>(a.objects.size()) *
                      (a.only_trials.empty() ? a.trials : static_cast<int>(a.only_trials.size()));
    int done = 0, successes = 0;
    for (const std::string& object : a.objects) {
      for (int k = 0; k < a.trials && !ctx.cancel.load(); ++k) {
        if (!a.only_trials.empty() && std::find(a.only_trials.begin(), a.only_trials.end(), k) == a.only_trials.end()) {
          continue;
        }
        study::Trial trial = study::MakeTrial(object, a.seed, k);
        executive::EpisodeResult r = RunStackEpisode(trial, a.out, ctx, options.robot_urdf, a.initial_goal_margin);
        result.episodes.push_back(study::MakeEpisodeRow(trial, study::Strategy::kGkplan, r));
        for (study::PlanRow& p : study::MakePlanRows(trial, study::Strategy::kGkplan, r)) result.plans.push_back(p);
        result.trials.push_back(std::move(trial));
        successes += result.episodes.back().success ? 1 : 0;
        bar.Update(++done, total, successes);
      }
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  try {
    study::WriteStudy(result, a.out);
  } catch (const std::runtime_error& e) {
    throw CliError(kExitBadInput, Format("--out: {}", e.what()));
  }
  std::cout << study::SummaryMarkdown(study::Summarise(result));
  if (!result.model.empty()) std::cout << "\n" << study::ModelMarkdown(study::SummariseModel(result.model));
  std::cout << Format("{} episodes and {} model episodes in {}; wrote the records, tables and figures to {}/ "
                      "(docs/study.md)\n",
                      result.episodes.size(), result.model.size(), Duration(seconds), a.out);
}

}  // namespace

void RegisterStudyCommand(CLI::App& app, CliContext& ctx) {
  auto args = std::make_shared<StudyArgs>();
  CLI::App* command = app.add_subcommand(
      "study", "The efficiency study: whole episodes on the simulated world, every strategy on the same trials "
               "(docs/study.md)");
  command->add_option("--object", args->objects, "cabinet, drawer, latched-door, fridge, maybe-locked (repeat or "
                                                 "comma-separate)")
      ->delimiter(',');
  command->add_option("--trials", args->trials, "trials per object")->capture_default_str();
  command->add_option("--seed", args->seed, "draws every trial's truth, markers and camera noise")
      ->capture_default_str();
  command->add_option("--strategies", args->strategies,
                      "gkplan, value-iteration, most-likely, identify-first, oracle (default: all)")
      ->delimiter(',');
  command->add_option("--out", args->out, "directory for the CSV files and the figures")->capture_default_str();
  command->add_option("--max-expansions", args->max_expansions, "belief-state expansions per plan (LAO*)")
      ->capture_default_str();
  command->add_option("--vi-max-expansions", args->vi_max_expansions, "expansions per plan of value iteration")
      ->capture_default_str();
  command->add_option("--robot-urdf", args->robot_urdf, "the arm (default: deploy/robots/pr2_arm.urdf)");
  command->add_flag("--no-arm", args->no_arm, "no reachability check (every pose reachable)");
  command->add_flag("--stack", args->stack,
                    "gkplan only, each episode as `gkplan episode` runs it: server, simworld, perception and bridge "
                    "over DDS");
  command->add_flag("--quiet", args->quiet, "no progress bar");
  command->add_option("--only-trial", args->only_trials,
                      "run only these trial numbers of the --trials drawn (repeat or comma-separate)")
      ->delimiter(',');
  command->add_flag("--episodes-json", args->episodes_json,
                    "also write every episode's whole record (steps, plans, beliefs) as "
                    "DIR/episodes/<object>-<trial>-<strategy>.json");
  command->add_option("--locked-prior", args->locked_prior,
                      "perception's prior on the all-rigid 'locked' candidate, in [0, 1); the others share the rest")
      ->capture_default_str();
  command->add_flag("--model", args->model,
                    "also run every candidate of every trial as the truth in the planner's own model (kinematic SIM, "
                    "no noise, no arm): the exact expected actions under the prior, DIR/model.csv and model.md");
  command->add_flag("--model-only", args->model_only,
                    "only the model episodes of --model, none on the simulated world (the trials are still rendered "
                    "and perceived)");
  command->add_option("--initial-goal-margin", args->initial_goal_margin,
                      "[m] the executive's goal margin from the first plan, every strategy (docs/executive.md)")
      ->capture_default_str();
  command->add_option("--sim", args->sim,
                      "kinematic or bullet: the SIM backend of every plan and belief update of the episodes on the "
                      "simulated world, every strategy (options.sim); the model episodes (--model) keep the "
                      "kinematic SIM")
      ->capture_default_str();
  command->add_flag("--plan-requests", args->plan_requests,
                    "also write every Plan request as DIR/plans/<object>-<trial>-<strategy>-plan-<n>.request.json "
                    "(replay or benchmark them one by one)");
  command->add_option("--from", args->from,
                      "run nothing: read DIR/episodes.csv and DIR/plans.csv of earlier runs (repeatable) and write "
                      "their summary and figures, together, into --out");
  // --server: plan on running gkplan-server instances instead of in-process.
  AddBackendOptions(command, ctx);
  command->callback([args, &ctx] { RunStudyCommand(*args, ctx); });
}

}  // namespace gkplan::client
