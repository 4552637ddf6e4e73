// SPDX-License-Identifier: Apache-2.0
// `gkplan episode`: starts gkplan-server (unless --server), gkplan-simworld,
// gkplan-perception node and gkplan-bridge on loopback in a DDS domain of
// their own, shows the episode from rt/gkplan/candidates and
// rt/gkplan/episode/status, stops every process when it ends, and completes
// the bridge's report with the world's true candidate (docs/episode.md).
#include "client/episode.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <functional>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "client/cli.h"
#include "core/util/format.h"
#include "gkplan/v1/episode.pb.h"
#include "proto/convert/world.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/topics.h"
#include "robot_bridge/executive/episode_json.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/render.h"
#include "robot_bridge/executive/true_candidate.h"

namespace gkplan::client {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct EpisodeArgs {
  std::string scenario;
  std::uint64_t seed = 0;
  std::string world_file;
  std::string report;
  std::vector<std::string> servers;
  std::string bin_dir;
  std::string dds_config;
  int domain = -1;
  double timeout_s = 300.0;
  int max_actions = 60;
  double initial_goal_margin = executive::ExecutiveOptions{}.initial_goal_margin;
  std::string robot_urdf;
  bool no_arm = false;
  double deadline_s = 30.0;
  int retries = 5;
  double grace_s = 5.0;
};

std::atomic<bool>* g_stop = nullptr;
extern "C" void OnStopSignal(int) {
  if (g_stop != nullptr) g_stop->store(true);
}

/// The directory of this executable.
fs::path SelfDir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : self.parent_path();
}

/// One child process: stdout and stderr into `log` (or stdout into a pipe),
/// SIGTERM when this process dies (PR_SET_PDEATHSIG), so that no child
/// outlives `gkplan episode`, even a SIGKILLed one.
class Child {
 public:
  Child(std::string name, const std::vector<std::string>& argv, const std::string& log, bool pipe_stdout)
      : name_(std::move(name)), log_(log) {
    int fds[2] = {-1, -1};
    if (pipe_stdout && ::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(name_ + ": pipe: " + std::strerror(errno));
    const pid_t parent = ::getpid();
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error(name_ + ": fork: " + std::strerror(errno));
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        ::dup2(fd, 2);
        if (!pipe_stdout) ::dup2(fd, 1);
      }
      if (pipe_stdout) ::dup2(fds[1], 1);
      ::signal(SIGINT, SIG_IGN);  // Ctrl-C reaches `gkplan episode`, which stops the children in order
      ::execv(args[0], args.data());
      std::fprintf(stderr, "exec %s: %s\n", args[0], std::strerror(errno));
      ::_exit(127);
    }
    if (pipe_stdout) {
      ::close(fds[1]);
      stdout_fd_ = fds[0];
    }
  }
  ~Child() {
    Stop(std::chrono::milliseconds(0));
    if (stdout_fd_ >= 0) ::close(stdout_fd_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// The exit code once it exited (128 + signal when killed), else nullopt.
  std::optional<int> Poll() {
    if (exit_code_ || pid_ <= 0) return exit_code_;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return exit_code_;
  }
  /// SIGTERM, then SIGKILL after `grace`; reaps it.
  void Stop(std::chrono::milliseconds grace) {
    if (pid_ <= 0 || Poll()) return;
    ::kill(pid_, SIGTERM);
    const Clock::time_point deadline = Clock::now() + grace;
    while (!Poll() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!Poll()) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      exit_code_ = 128 + SIGKILL;
    }
  }
  /// The first line on its stdout starting with `prefix`, waiting up to `timeout`.
  std::optional<std::string> ReadLine(const std::string& prefix, std::chrono::milliseconds timeout) {
    const Clock::time_point deadline = Clock::now() + timeout;
    std::string buffer;
    while (Clock::now() < deadline && !Poll()) {
      pollfd p{stdout_fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      char c[256];
      const ssize_t n = ::read(stdout_fd_, c, sizeof c);
      if (n <= 0) break;
      buffer.append(c, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = buffer.find('\n')) != std::string::npos) {
        std::string line = buffer.substr(0, nl);
        buffer.erase(0, nl + 1);
        if (line.rfind(prefix, 0) == 0) return line.substr(prefix.size());
      }
    }
    return std::nullopt;
  }
  const std::string& name() const { return name_; }
  const std::string& log() const { return log_; }

 private:
  std::string name_;
  std::string log_;
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::optional<int> exit_code_;
};

std::string Binary(const EpisodeArgs& args, const std::string& name) {
  const fs::path dir = args.bin_dir.empty() ? SelfDir() : fs::path(args.bin_dir);
  const fs::path p = dir / name;
  if (!fs::exists(p)) {
    throw CliError(kExitBadInput, Format("--bin-dir: {}: no {} there (build it: cmake --build build --target {})",
                                         dir.string(), name, name));
  }
  return p.string();
}

std::string Num(double x) { return Format("{}", x); }

/// The world of the episode and a file holding it (for gkplan-simworld).
WorldSpec LoadWorld(const EpisodeArgs& args, const std::string& dir, std::string* file) {
  if (args.scenario.empty() == args.world_file.empty()) {
    throw CliError(kExitBadInput, "episode: give exactly one of --scenario NAME and --world FILE");
  }
  if (!args.world_file.empty()) {
    std::string text;
    try {
      text = ReadInput(args.world_file);
    } catch (const CliError& e) {
      throw CliError(kExitBadInput, Format("--world: {}", e.what()));
    }
    try {
      WorldSpec world = convert::ParseWorldJson(text, args.world_file);
      *file = fs::absolute(args.world_file).string();
      return world;
    } catch (const InvalidArgument& e) {
      throw CliError(kExitBadInput, Format("--world: {}: {}", args.world_file, e.what()));
    }
  }
  Scenario scenario;
  try {
    scenario = MakeScenario(args.scenario, args.seed);
  } catch (const InvalidArgument& e) {
    throw CliError(kExitBadInput, Format("--scenario: {}", e.what()));
  }
  WorldSpec world = MakeWorld(scenario);
  *file = dir + "/world.json";
  WriteOutput(*file, convert::ToJson(convert::WorldToProto(world)));
  return world;
}

const Vertex* FindVertex(const WorldSpec& world, const std::string& id) {
  for (const Vertex& v : world.vertices) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

std::string Join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : sep) + p;
  return out;
}

void Say(const std::string& line) {
  std::cout << line << std::endl;
}

void RunEpisodeCommand(const EpisodeArgs& args, CliContext& ctx) {
  if (!(args.timeout_s > 0.0)) throw CliError(kExitBadInput, Format("--time-limit: {}: expected > 0 [s]", args.timeout_s));
  if (args.max_actions <= 0) throw CliError(kExitBadInput, Format("--max-actions: {}: expected > 0", args.max_actions));
  if (!(args.initial_goal_margin >= 0.0 && std::isfinite(args.initial_goal_margin))) {
    throw CliError(kExitBadInput,
                   Format("--initial-goal-margin: {}: expected a finite distance >= 0 m", args.initial_goal_margin));
  }
  if (args.domain > static_cast<int>(dds::kMaxDomainId)) {
    throw CliError(kExitBadInput, Format("--domain: {}: expected 0..{}", args.domain, dds::kMaxDomainId));
  }
  // Where the report and the processes' logs go.
  const std::string report = args.report.empty()
                                 ? (fs::temp_directory_path() / Format("gkplan-episode-{}", ::getpid())).string()
                                 : args.report;
  std::error_code ec;
  fs::create_directories(report + "/logs", ec);
  if (ec) throw CliError(kExitBadInput, Format("--report: {}: cannot create: {}", report, ec.message()));
  fs::remove(report + "/episode.json", ec);

  std::string world_file;
  const WorldSpec world = LoadWorld(args, report, &world_file);
  const Vertex* grasp = FindVertex(world, world.grasp_vertex);
  if (grasp == nullptr) throw CliError(kExitBadInput, Format("--world: grasp_vertex: \"{}\": not a vertex", world.grasp_vertex));
  double displacement = world.goal.displacement;
  if (world.goal.kind == Goal::Kind::kTarget) {
    displacement = (world.goal.target.translation() - grasp->pose.translation()).norm();
  }
  const double tag_size = world.markers.empty() ? 0.05 : world.markers.front().size;

  std::string dds_config = args.dds_config;
  if (dds_config.empty()) dds_config = FindRepoFile("deploy/cyclonedds/loopback.xml");
  if (dds_config.empty()) {
    throw CliError(kExitBadInput, "--dds-config: deploy/cyclonedds/loopback.xml not found next to the binary or in "
                                  "the source tree: give the file");
  }
  std::string urdf = args.robot_urdf;
  if (urdf.empty() && !args.no_arm) urdf = FindRepoFile("deploy/robots/pr2_arm.urdf");
  const std::uint32_t domain =
      args.domain >= 0 ? static_cast<std::uint32_t>(args.domain) : dds::ReserveDomainId(1);

  const std::string server_bin = args.servers.empty() ? Binary(args, "gkplan-server") : "";
  const std::string simworld_bin = Binary(args, "gkplan-simworld");
  const std::string perception_bin = Binary(args, "gkplan-perception");
  const std::string bridge_bin = Binary(args, "gkplan-bridge");

  std::atomic<bool> stop{false};
  g_stop = &stop;
  std::signal(SIGTERM, OnStopSignal);
  std::signal(SIGHUP, OnStopSignal);
  auto interrupted = [&] { return stop.load() || ctx.cancel.load(); };

  Say(Format("episode: world '{}' ({}), DDS domain {}, logs in {}/logs", world.name, world_file, domain, report));
  // Children are stopped in reverse order of starting (the bridge first).
  std::vector<std::unique_ptr<Child>> children;
  const std::chrono::milliseconds grace(static_cast<long long>(args.grace_s * 1000.0));
  auto stop_all = [&] {
    for (auto it = children.rbegin(); it != children.rend(); ++it) (*it)->Stop(grace);
  };
  struct StopAll {
    std::function<void()> f;
    ~StopAll() { f(); }
  } stop_guard{stop_all};

  std::vector<std::string> servers = args.servers;
  if (servers.empty()) {
    children.push_back(std::make_unique<Child>(
        "gkplan-server", std::vector<std::string>{server_bin, "--listen", "127.0.0.1:0"}, report + "/logs/server.log",
        true));
    const auto port = children.back()->ReadLine("listening on ", std::chrono::seconds(30));
    if (!port) {
      throw CliError(kExitEpisodeStopped,
                     Format("gkplan-server did not start (see {}/logs/server.log)", report));
    }
    servers.push_back(*port);
    Say(Format("server: {} (started)", *port));
  } else {
    Say(Format("server: {} (given)", Join(servers, ",")));
  }

  const std::string domain_text = Format("{}", domain);
  dds::Participant participant({domain, dds_config});
  dds::Reader<dds::CandidatesTopic> candidates(participant);
  dds::Reader<dds::EpisodeStatusTopic> statuses(participant);

  std::vector<std::string> sim_argv = {simworld_bin, "--world", world_file, "--domain", domain_text, "--dds-config",
                                       dds_config};
  children.push_back(std::make_unique<Child>("gkplan-simworld", sim_argv, report + "/logs/simworld.log", false));
  const Eigen::Vector3d g = grasp->pose.translation();
  std::vector<std::string> perception_argv = {
      perception_bin, "node", "--grasp", Format("{},{},{}", Num(g.x()), Num(g.y()), Num(g.z())), "--displacement",
      Num(displacement), "--tag-size", Num(tag_size), "--domain", domain_text, "--dds-config", dds_config};
  children.push_back(
      std::make_unique<Child>("gkplan-perception", perception_argv, report + "/logs/perception.log", false));
  std::vector<std::string> bridge_argv = {bridge_bin,   "--server",       Join(servers, ","), "--domain",
                                          domain_text,  "--dds-config",   dds_config,         "--report",
                                          report,       "--max-actions",  Format("{}", args.max_actions),
                                          "--deadline", Num(args.deadline_s), "--retries", Format("{}", args.retries),
                                          "--robot",    world.name};
  bridge_argv.insert(bridge_argv.end(), {"--initial-goal-margin", Num(args.initial_goal_margin)});
  if (!urdf.empty()) {
    bridge_argv.push_back("--robot-urdf");
    bridge_argv.push_back(urdf);
  }
  if (!ctx.backend.token_file.empty()) {
    bridge_argv.push_back("--token-file");
    bridge_argv.push_back(ctx.backend.token_file);
  }
  if (!ctx.backend.tls_ca.empty()) bridge_argv.insert(bridge_argv.end(), {"--tls-ca", ctx.backend.tls_ca});
  if (!ctx.backend.tls_cert.empty()) bridge_argv.insert(bridge_argv.end(), {"--tls-cert", ctx.backend.tls_cert});
  if (!ctx.backend.tls_key.empty()) bridge_argv.insert(bridge_argv.end(), {"--tls-key", ctx.backend.tls_key});
  children.push_back(std::make_unique<Child>("gkplan-bridge", bridge_argv, report + "/logs/bridge.log", false));
  Child& bridge = *children.back();

  // Show the episode until the bridge exits.
  std::optional<Problem> problem;
  std::string last_status;
  std::string reason;
  bool done = false;
  const Clock::time_point deadline = Clock::now() + std::chrono::milliseconds(static_cast<long long>(args.timeout_s * 1000));
  std::optional<int> bridge_code;
  std::string failure;
  while (!(bridge_code = bridge.Poll())) {
    if (interrupted()) {
      failure = "interrupted: every process stopped";
      break;
    }
    if (Clock::now() > deadline) {
      failure = Format("the episode did not end within --time-limit {} s", args.timeout_s);
      break;
    }
    for (auto& child : children) {
      if (child.get() == &bridge) continue;
      if (auto code = child->Poll()) {
        failure = Format("{} exited with code {} before the episode ended (see {})", child->name(), *code, child->log());
      }
    }
    if (!failure.empty()) break;
    if (auto set = candidates.Take()) {
      try {
        const v1::PlanningProblem proto = dds::UnpackProblem(*set);
        problem = convert::FromProto(proto, "candidates.problem");
        WriteOutput(report + "/candidates.json", convert::ToJson(proto));
        std::vector<std::string> names;
        for (const Mechanism& m : problem->candidates) names.push_back(m.name);
        Say(Format("candidates: {} found by perception ({}), {} vertices", names.size(), Join(names, ", "),
                   problem->vertices.size()));
      } catch (const InvalidArgument& e) {
        Say(Format("candidates: unusable set: {}", e.what()));
      }
    }
    while (auto status = statuses.Take(std::chrono::milliseconds(50))) {
      if (status->message == last_status) continue;
      last_status = status->message;
      Say(Format("[{} step {} replans {}] {}", dds::EpisodeStateName(status->state), status->step, status->replans,
                 status->message));
      if (status->done) {
        done = true;
        reason = status->message;
      }
    }
  }
  if (!failure.empty()) {
    stop_all();
    throw CliError(interrupted() ? kExitEpisodeStopped : kExitEpisodeStopped, Format("episode stopped: {}", failure));
  }
  while (auto status = statuses.Take(std::chrono::milliseconds(done ? 0 : 300))) {
    if (status->done) reason = status->message;
  }
  stop_all();

  // The report: the bridge's episode.json with the world's truth added.
  const std::string json_path = report + "/episode.json";
  v1::Episode episode;
  bool have_report = false;
  if (fs::exists(json_path)) {
    convert::ParseJson(ReadInput(json_path), &episode, json_path);
    have_report = true;
    if (problem) {
      std::string truth;
      try {
        truth = executive::TrueCandidate(world.truth, problem->vertices, problem->candidates);
        if (truth.empty()) truth = executive::TrueCandidateByAxis(world, *problem);
      } catch (const InvalidArgument& e) {
        Say(Format("true candidate: cannot compare the truth with the candidates: {}", e.what()));
      }
      episode.set_true_candidate(truth);
      WriteOutput(json_path, convert::ToJson(episode));
      Say(Format("true candidate: {} (the world's '{}')", truth.empty() ? "none of the candidates" : truth,
                 world.truth.name));
      // path.svg again, now with the true axis the bridge could not know.
      try {
        const executive::EpisodeResult result = executive::EpisodeFromProto(episode, json_path);
        executive::WriteSvgAndPng(
            executive::RenderPathSvg(result, executive::FirstAxis(world.truth, world.vertices),
                                     executive::BelievedAxes(result, *problem)),
            report + "/path.svg", report + "/path.png");
      } catch (const std::exception& e) {
        Say(Format("path.png: not redrawn with the true axis: {}", e.what()));
      }
    }
    for (int k = 0; k < episode.plans_size(); ++k) {
      const v1::EpisodePlan& p = episode.plans(k);
      Say(Format("plan {} before step {} ({}): {}, {} nodes, expected cost {}, {} ms", k, p.step(), p.why(), p.status(),
                 p.solution_size(), p.expected_cost(), p.planning_ms()));
    }
  }
  if (have_report) {
    Say(Format("report: {}/episode.json, {}/belief.png, {}/path.png (logs in {}/logs)", report, report, report, report));
  }
  if (*bridge_code == 0) {
    Say(Format("outcome: success: {}", reason));
    return;
  }
  if (*bridge_code == kExitEpisodeStopped) {
    throw CliError(kExitEpisodeStopped, Format("episode stopped: {}", reason.empty() ? "(no status)" : reason));
  }
  throw CliError(kExitEpisodeStopped,
                 Format("episode stopped: gkplan-bridge exited with code {} (see {})", *bridge_code, bridge.log()));
}

}  // namespace

void RegisterEpisodeCommand(CLI::App& app, CliContext& ctx) {
  auto args = std::make_shared<EpisodeArgs>();
  CLI::App* command = app.add_subcommand(
      "episode", "Run one whole episode on this machine: server, simulated world, perception and bridge over DDS "
                 "(docs/episode.md)");
  command->add_option("--scenario", args->scenario, "a bundled scenario's world (gkplan scenario --list)");
  command->add_option("--seed", args->seed, "with --scenario: places the markers and picks the true mechanism");
  command->add_option("--world", args->world_file, "a world file instead (gkplan.v1.World JSON, docs/worlds.md)");
  command->add_option("--report", args->report,
                      "write episode.json, belief.png, path.png and logs/ here (default: a temporary directory)");
  command->add_option("--bin-dir", args->bin_dir, "where gkplan-server, -simworld, -perception, -bridge are "
                                                  "(default: next to this gkplan)");
  command->add_option("--dds-config", args->dds_config,
                      "Cyclone DDS XML for every process (default: deploy/cyclonedds/loopback.xml)");
  command->add_option("--domain", args->domain, "DDS domain id (default: from the process id, 1..231)");
  command->add_option("--time-limit", args->timeout_s, "stop everything after this long [s]")->capture_default_str();
  command->add_option("--max-actions", args->max_actions, "the bridge's step budget")->capture_default_str();
  command->add_option("--initial-goal-margin", args->initial_goal_margin,
                      "[m] the bridge's goal margin from the first plan (docs/executive.md)")
      ->capture_default_str();
  command->add_option("--robot-urdf", args->robot_urdf, "the arm (default: deploy/robots/pr2_arm.urdf)");
  command->add_flag("--no-arm", args->no_arm, "no reachability check (every pose reachable)");
  command->add_option("--deadline", args->deadline_s, "the bridge's deadline per planning call [s]")
      ->capture_default_str();
  command->add_option("--retries", args->retries, "the bridge's retries of an unreachable planner")
      ->capture_default_str();
  command->add_option("--grace", args->grace_s, "SIGTERM to SIGKILL when stopping a process [s]")
      ->capture_default_str();
  // --server (use running servers instead of starting one), TLS and token for the bridge.
  AddBackendOptions(command, ctx);
  command->callback([args, &ctx] {
    EpisodeArgs a = *args;
    a.servers = ctx.backend.servers;
    RunEpisodeCommand(a, ctx);
  });
}

}  // namespace gkplan::client
