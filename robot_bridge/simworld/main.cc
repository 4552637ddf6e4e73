// SPDX-License-Identifier: Apache-2.0
// gkplan-simworld: the simulated robot, camera and object on DDS
// (docs/simworld.md).
//
//   gkplan-simworld --scenario drawer --seed 3 --domain 7 --dds-config deploy/cyclonedds/loopback.xml
//
// Exit codes: 0 after SIGTERM / SIGINT; 1 a DDS failure (or an internal
// error); 2 a bad flag, world or scenario (one line naming the field).
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>

#include "core/util/format.h"
#include "robot_bridge/dds/participant.h"
#include "robot_bridge/dds/topics.h"
#include "robot_bridge/simworld/node.h"

namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void OnSignal(int /*signal*/) { g_stop.store(true); }

void InstallSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
}

constexpr int kExitDds = 1;
constexpr int kExitBadInput = 2;

}  // namespace

int main(int argc, char** argv) {
  namespace sw = gkplan::simworld;
  namespace dds = gkplan::dds;
  InstallSignalHandlers();
  auto log = spdlog::stderr_logger_mt("gkplan-simworld");

  sw::NodeOptions options;
  options.domain_id = dds::DefaultDomainId();
  double rate = 0.0;
  bool verbose = false;
  CLI::App app{"gkplan-simworld: the simulated robot, camera and object on DDS (docs/simworld.md)"};
  auto* world_opt =
      app.add_option("--world", options.world_file, "A world file (gkplan.v1.World JSON, docs/worlds.md)");
  auto* scenario_opt =
      app.add_option("--scenario", options.scenario, "A bundled scenario's world instead (gkplan scenario --list)");
  world_opt->excludes(scenario_opt);
  app.add_option("--seed", options.seed, "Draws the scenario's true mechanism (with --scenario)")->needs(scenario_opt);
  app.add_option("--domain", options.domain_id, "DDS domain id, 0..232 (default: $ROS_DOMAIN_ID or 0)");
  app.add_option("--dds-config", options.dds_config, "Cyclone DDS XML configuration (default: $CYCLONEDDS_URI)");
  auto* rate_opt = app.add_option(
      "--rate", rate,
      gkplan::Format("Frames per second (default: the world's camera.frameRate, at most {})", sw::kDefaultMaxRate));
  app.add_option("--truth-log", options.truth_log,
                 "Write the true vertex poses as JSON lines to this file, replacing it (tests and logs only)");
  app.add_flag("--no-noise", options.no_noise, "A perfect sensor: no depth or image noise");
  app.add_flag("-v,--verbose", verbose, "Log every ignored command");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  if (verbose) log->set_level(spdlog::level::debug);
  if (*rate_opt) options.rate = rate;

  try {
    const gkplan::WorldSpec world = sw::LoadWorld(options);
    sw::SimNode node(world, options);
    log->info("ready: world '{}', domain {}, {} Hz; publishing {}, {}, {}, {}, {}; subscribing {}", world.name,
              node.domain_id(), node.rate(), dds::ColorImageTopic::kName, dds::DepthImageTopic::kName,
              dds::CameraInfoTopic::kName, dds::CameraPoseTopic::kName, dds::EeStateTopic::kName,
              dds::EeCommandTopic::kName);
    node.Run(g_stop);
    log->info("stopping: {} frames published, last command answered {}", node.frames(), node.last_seq());
  } catch (const gkplan::InvalidArgument& e) {
    std::cerr << "gkplan-simworld: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const dds::DdsError& e) {
    std::cerr << "gkplan-simworld: " << e.what() << '\n';
    return kExitDds;
  } catch (const std::exception& e) {
    std::cerr << "gkplan-simworld: internal error: " << e.what() << '\n';
    return kExitDds;
  }
  // The node (participant, writers, reader) is gone here.
  log->info("stopped");
  return 0;
}
