// SPDX-License-Identifier: Apache-2.0
// `gkplan topics`: the gkplan DDS topics from the command line. The one CLI
// command that speaks DDS; it lives in gkplan_client_topics so that the rest
// of gkplan_client does not depend on Cyclone DDS.
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace gkplan::client {

struct CliContext;

/// `topics list`: every gkplan topic with its DDS type name and QoS.
/// `topics echo TOPIC [--count N] [--timeout S] [--domain D] [--dds-config FILE]`:
/// one JSON object per line for each valid sample of TOPIC (images as a
/// summary: stamp, frame, size, encoding, byte count; candidate sets with the
/// problem as protobuf JSON). Exit 0 after N samples (N = 0: until Ctrl-C);
/// exit 1 `no sample on TOPIC within S s (K received)` when S seconds pass
/// without a sample; exit 2 for an unknown topic (the message lists the known
/// ones) or a bad domain or configuration file.
void RegisterTopicsCommands(CLI::App& app, CliContext& ctx);

}  // namespace gkplan::client
