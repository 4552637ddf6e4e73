// SPDX-License-Identifier: Apache-2.0
#include "perception/scene_json.h"

#include <google/protobuf/util/json_util.h>

#include <cstdlib>
#include <iostream>

#include "perception/scene.pb.h"

namespace gkplan::perception {
namespace {

namespace pb = gkplan::perception::v1;

void Set(const Eigen::Vector3d& p, google::protobuf::RepeatedField<double>* out) {
  out->Clear();
  for (int k = 0; k < 3; ++k) out->Add(p[k]);
}

pb::Scene SceneMessage(const Scene& scene) {
  pb::Scene out;
  for (const auto& m : scene.markers) {
    pb::Marker* marker = out.add_markers();
    marker->set_id(m.id);
    if (!m.X_CM) continue;
    Set(m.X_CM->translation(), marker->mutable_pose()->mutable_position());
    const Eigen::Quaterniond q(m.X_CM->linear());
    for (double c : {q.w(), q.x(), q.y(), q.z()}) marker->mutable_pose()->add_orientation(c);
  }
  for (const auto& s : scene.segments) {
    pb::Plane* plane = out.add_planes();
    Set(s.coefficients.head<3>(), plane->mutable_normal());
    plane->set_offset(s.coefficients[3]);
    plane->set_inliers(s.pixels);
  }
  for (const auto& r : scene.rectangles) {
    pb::Rectangle* rect = out.add_rectangles();
    rect->set_plane(r.segment);
    for (const auto& c : r.Corners()) {
      auto* corner = rect->add_corners();
      for (int k = 0; k < 3; ++k) corner->add_values()->set_number_value(c[k]);
    }
  }
  for (const auto& a : scene.axes) {
    pb::Axis* axis = out.add_axes();
    axis->set_type(a.type == JointType::kPrismatic ? pb::PRISMATIC : pb::REVOLUTE);
    axis->set_name(a.name);
    Set(a.direction, axis->mutable_direction());
    Set(a.point, axis->mutable_point());
    axis->set_rectangle(a.rectangle);
  }
  return out;
}

std::string Print(const pb::Scene& scene) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;  // empty lists as [], id 0 as 0
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(scene, &json, options);
  if (!status.ok()) {
    // Only a non-finite number fails to print: perception produced one.
    std::cerr << "gkplan-perception: internal error: scene not printable as JSON: " << status.message() << "\n";
    std::abort();
  }
  return json;
}

}  // namespace

std::string SceneToJson(const Scene& scene) { return Print(SceneMessage(scene)); }

std::string SceneToJson(const PerceptionResult& result) {
  pb::Scene out = SceneMessage(result);
  pb::Grasp* grasp = out.mutable_grasp();
  Set(result.grasp_C, grasp->mutable_point());
  for (std::size_t c = 0; c < result.problem.candidates.size(); ++c) {
    pb::Candidate* candidate = grasp->add_candidates();
    candidate->set_name(result.problem.candidates[c].name);
    candidate->set_axis(c < result.axis_of.size() ? result.axis_of[c] : -1);
  }
  for (const auto& w : result.warnings) grasp->add_warnings(w);
  return Print(out);
}

}  // namespace gkplan::perception
