// SPDX-License-Identifier: Apache-2.0
// The report pictures of an episode as SVG (hand-written XML, like `gkplan
// render`), and their PNG versions through rsvg-convert (librsvg2-bin).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <set>
#include <string>

#include <vector>

#include "robot_bridge/executive/executive.h"

namespace gkplan::executive {

/// belief.svg: one line per candidate, its probability (0..1) over the steps
/// (step 0 = the prior of the first plan), one stable colour per candidate,
/// named in a legend; replans marked by dashed vertical lines. Elements:
/// `<polyline class="belief" data-candidate="NAME">` per candidate,
/// `<line class="replan" data-step="K">` per replan.
std::string RenderBeliefSvg(const EpisodeResult& result);

/// A joint axis drawn on path.svg: a point and a direction in W [m].
struct AxisLine {
  bool revolute = true;  ///< false: a prismatic axis, drawn from the goal vertex's start
  Eigen::Vector3d point_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitZ();
  std::string label;
};

/// path.svg: the goal vertex's path seen from above (W x-y plane; x up the
/// page is away from the object), the true axis when given, and the axis of
/// the most likely candidate at each plan (`believed_axes[k]` for plan k, an
/// empty optional when that candidate has no articulated joint). Elements:
/// `<polyline class="path">`, `<circle class="step">` per step,
/// `<g class="axis" data-kind="true|believed" data-plan="K">` per axis.
std::string RenderPathSvg(const EpisodeResult& result, const std::optional<AxisLine>& true_axis,
                          const std::vector<std::optional<AxisLine>>& believed_axes);

/// The axis of the first articulated joint (first non-rigid mode of the first
/// edge that has one, passing over the edges named in `skip`) of `mechanism`,
/// in W, from `vertices` (the poses its joints' frames are read from); empty
/// when every such edge is rigid.
std::optional<AxisLine> FirstAxis(const Mechanism& mechanism, const std::vector<Vertex>& vertices,
                                  const std::set<std::string>& skip = {});

/// FirstAxis of the most likely candidate of every plan of `result`
/// (PlanRecord::believed), looked up by name in `problem.candidates`.
std::vector<std::optional<AxisLine>> BelievedAxes(const EpisodeResult& result, const Problem& problem);

/// Writes `svg` to `svg_path`, then `rsvg-convert -f png -o png_path svg_path`.
/// @throws std::runtime_error naming the file when it cannot be written, or
///   when rsvg-convert is missing (install librsvg2-bin) or fails.
void WriteSvgAndPng(const std::string& svg, const std::string& svg_path, const std::string& png_path);

}  // namespace gkplan::executive
