// SPDX-License-Identifier: Apache-2.0
// gkplan-bridge: one robot's episode — the executive over DDS with the
// planning service over gRPC (docs/episode.md).
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "client/remote.h"
#include "core/gkgraph/types.h"
#include "robot_bridge/bridge/bridge.h"
#include "robot_bridge/dds/participant.h"

namespace {

std::atomic<bool> g_stop{false};

extern "C" void OnSignal(int) { g_stop.store(true); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gkplan-bridge: sense-plan-act over DDS with the gkplan planning service (docs/episode.md)"};
  gkplan::bridge::BridgeOptions options;
  options.domain_id = gkplan::dds::DefaultDomainId();
  std::vector<std::string> servers;
  std::string token_file;
  double deadline_s = 30.0;
  int retries = 5;
  double candidates_timeout_s = 60.0;
  double state_timeout_s = 20.0;
  std::vector<double> stance;
  auto& client = options.planner.client;
  app.add_option("--server", servers, "gkplan-server address(es) host:port, comma-separated; tried in order (failover)")
      ->delimiter(',')
      ->required();
  app.add_option("--token-file", token_file, "bearer token file (the server's ROBOT TOKEN lines work)")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-ca", client.tls_ca, "PEM of the CA that signed the servers' certificates (enables TLS)")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-cert", client.tls_cert, "PEM client certificate (mutual TLS)")->check(CLI::ExistingFile);
  app.add_option("--tls-key", client.tls_key, "PEM client key (mutual TLS)")->check(CLI::ExistingFile);
  app.add_option("--tls-server-name", client.tls_server_name, "expected name in the servers' certificates");
  app.add_option("--deadline", deadline_s, "deadline of one planning call, retries on other servers included [s]; 0 = none")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--retries", retries, "retries of a call that failed with UNAVAILABLE or DEADLINE_EXCEEDED")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--domain", options.domain_id, "DDS domain id (default: $ROS_DOMAIN_ID, else 0)")
      ->check(CLI::Range(0u, gkplan::dds::kMaxDomainId));
  app.add_option("--dds-config", options.dds_config, "Cyclone DDS XML (e.g. deploy/cyclonedds/loopback.xml); "
                                                       "default $CYCLONEDDS_URI")
      ->check(CLI::ExistingFile);
  app.add_option("--report", options.report_dir, "write episode.json, belief.png and path.png (and .svg) here");
  app.add_option("--max-actions", options.max_actions, "stop after this many commands")->capture_default_str();
  app.add_option("--initial-goal-margin", options.initial_goal_margin,
                 "[m] added to a displacement goal from the first plan on (the hand's lag); 0 = only after a "
                 "first shortfall")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--step", options.step, "[m] per unit force of every command; 0 = the candidate set's")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-expansions", options.max_expansions,
                 "cap on the belief-state expansions of every plan (a capped plan is executed and replanned at "
                 "its frontier); 0 = the candidate set's own cap")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--locked-prior", options.locked_prior,
                 "prior of the all-rigid 'locked' candidate added when the set has none; 0 = never")
      ->capture_default_str();
  app.add_option("--robot-urdf", options.robot_urdf,
                 "the arm (deploy/robots/pr2_arm.urdf): check every commanded pose with its IK; "
                 "without it every pose counts as reachable");
  app.add_option("--orientation", options.orientation,
                 "what the arm must match of a commanded hand pose: full, or position-only (a grip that lets "
                 "the hand turn about the handle)")
      ->capture_default_str();
  app.add_option("--stance", stance, "PR2 stance X,Y,YAW,LIFT: base footprint [m, m, rad] and torso lift [m] "
                                     "(default 0.75,0,3.14159,0.2: facing the bundled objects)")
      ->delimiter(',')
      ->expected(4);
  app.add_option("--robot", options.robot, "this robot's name (request ids, log lines)")->capture_default_str();
  app.add_option("--candidates-timeout", candidates_timeout_s, "wait this long for rt/gkplan/candidates [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--state-timeout", state_timeout_s, "wait this long for the ee_state answering a command [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : gkplan::bridge::kExitBadInput;
  }

  std::signal(SIGTERM, OnSignal);
  std::signal(SIGINT, OnSignal);
  client.servers = servers;
  client.timeout = std::chrono::milliseconds(static_cast<long long>(deadline_s * 1000.0));
  client.cancel = &g_stop;
  options.planner.retry.max_retries = retries;
  options.candidates_timeout = std::chrono::milliseconds(static_cast<long long>(candidates_timeout_s * 1000.0));
  options.state_timeout = std::chrono::milliseconds(static_cast<long long>(state_timeout_s * 1000.0));
  if (stance.size() == 4) {
    options.stance_x = stance[0];
    options.stance_y = stance[1];
    options.stance_yaw = stance[2];
    options.torso_lift = stance[3];
  }
  options.stop = &g_stop;
  try {
    if (!token_file.empty()) client.token = gkplan::client::ReadTokenFile(token_file);
    return gkplan::bridge::RunBridge(options);
  } catch (const gkplan::InvalidArgument& e) {
    std::fprintf(stderr, "gkplan-bridge: %s\n", e.what());
    return gkplan::bridge::kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gkplan-bridge: %s\n", e.what());
    return gkplan::bridge::kExitFailure;
  }
}
