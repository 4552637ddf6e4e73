// SPDX-License-Identifier: Apache-2.0
// The policy drawing of `gkplan render`: a PlanResponse as a self-contained
// SVG graph (hand-written XML, no library).
#pragma once

#include <string>

#include "gkplan/v1/gkplan.pb.h"

namespace CLI {
class App;
}  // namespace CLI

namespace gkplan::client {

struct CliContext;

struct RenderOptions {
  /// Deepest BFS layer drawn (node 0 is layer 0); nodes below it are replaced
  /// by an ellipsis marker under their parent.
  int max_depth = 8;
};

/// Draws the policy of `response` as a graph from node 0, top-down in layers
/// by BFS depth: each node a rounded box with its id, action index and force
/// (3 decimals), the goal vertex's displacement from its position at node 0
/// [m], its value and a stacked bar of its belief (one stable colour per
/// candidate, named in a legend at the top). GOAL boxes are green, DEAD END
/// red, frontier (not expanded) grey and dashed. Each outcome is an arrow
/// labelled with its probability and candidates; an outcome that leads back
/// to the same or an earlier layer is a curved arrow. A title line carries
/// the status, expected cost and stats.
///
/// The SVG is well-formed XML for machines too: one `<g class="node"
/// data-id=".." data-kind="goal|dead-end|frontier|inner">` per drawn node, one
/// `<g class="edge" data-from=".." data-to=".." data-p="..">` per drawn outcome
/// with a `<text class="edge-label">`, one `<g class="cut">` per node whose
/// outcomes fall below the depth limit, one `<text class="legend-name">` per
/// candidate.
/// @param request the request that produced `response`, or nullptr. With it,
///   candidates are shown by name and the displacement is the goal vertex's;
///   without it, candidates are `#index` and the displacement is the largest
///   of any vertex.
/// @param options depth limit; a negative `max_depth` is treated as 0.
/// A response without node 0 gives an SVG with the title and "no start node".
std::string RenderPolicySvg(const v1::PlanResponse& response, const v1::PlanRequest* request,
                            const RenderOptions& options);

/// `render FILE [--request REQ] [--out SVG] [--depth N] [--png PNG]`
/// (render_commands.cc). Exit 2 for unreadable or bad input files and an
/// unwritable output; exit 1 when `--png` is given and rsvg-convert is not on
/// PATH or fails.
void RegisterRenderCommands(CLI::App& app, CliContext& ctx);

}  // namespace gkplan::client
