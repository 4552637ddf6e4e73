// SPDX-License-Identifier: Apache-2.0
// What the robot-side fault tests (dds_fault_test.cc, node_fault_test.cc)
// share: gkplan-server on a free port, gkplan-bridge's command line and its
// report. Needs the GKPLAN_E2E_DEFS of tests/e2e/CMakeLists.txt.
#pragma once

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "gkplan/v1/episode.pb.h"
#include "proto/convert/convert.h"
#include "tests/e2e/process.h"

namespace gkplan::e2e {

inline const std::string kConfig = std::string(GKPLAN_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml";
inline const std::string kUrdf = std::string(GKPLAN_SOURCE_DIR) + "/deploy/robots/pr2_arm.urdf";

/// gkplan-server on a free port, stopped with the test.
struct Server {
  explicit Server(const std::string& dir)
      : process(std::vector<std::string>{GKPLAN_SERVER_BIN, "--listen", "127.0.0.1:0"}, dir + "/server.out",
                dir + "/server.err") {
    const auto line = process.StdoutLine("listening on 127.0.0.1:", std::chrono::seconds(60));
    if (!line) throw std::runtime_error("gkplan-server did not start: " + process.err());
    address = "127.0.0.1:" + std::to_string(std::stoi(*line));
  }
  Process process;
  std::string address;
};

/// gkplan-bridge against `server` in `domain`, its report in `report`;
/// `state_timeout` [s] for each command's ee_state.
inline std::vector<std::string> BridgeArgv(std::uint32_t domain, const std::string& server, const std::string& report,
                                           const std::string& state_timeout = "20") {
  return {GKPLAN_BRIDGE_BIN, "--server", server, "--domain", std::to_string(domain), "--dds-config", kConfig,
          "--report", report, "--robot-urdf", kUrdf, "--candidates-timeout", "60", "--state-timeout", state_timeout};
}

/// The bridge's report dir/episode.json.
inline v1::Episode ReadEpisode(const std::string& dir) {
  v1::Episode episode;
  convert::ParseJson(ReadText(dir + "/episode.json"), &episode, dir + "/episode.json");
  return episode;
}

}  // namespace gkplan::e2e
