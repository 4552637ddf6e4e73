// SPDX-License-Identifier: Apache-2.0
// `gkplan episode`: one whole episode on this machine — gkplan-server,
// gkplan-simworld, gkplan-perception node and gkplan-bridge started on
// loopback in a DDS domain of their own, the episode shown as it goes, the
// report written (docs/episode.md). In gkplan_client_episode, which speaks
// DDS, so that gkplan_client does not.
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace gkplan::client {

struct CliContext;

/// Exit status of `gkplan episode` when the episode stopped with a reason
/// (cannot open, unexplained, planner unreachable, out of reach, ...).
inline constexpr int kExitEpisodeStopped = 3;

/// `episode --scenario NAME [--seed S] | --world FILE [--report DIR]
/// [--server ADDR] ...`: exit 0 when the object opened, 3 when the episode
/// stopped with a reason, 2 for bad input (naming the flag or field).
void RegisterEpisodeCommand(CLI::App& app, CliContext& ctx);

}  // namespace gkplan::client
