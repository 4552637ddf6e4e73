// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/executive/episode_json.h"

#include <google/protobuf/util/json_util.h>

#include <stdexcept>

#include "proto/convert/convert.h"

namespace gkplan::executive {
namespace {

v1::Vec3 Vec(const Eigen::Vector3d& p) {
  v1::Vec3 v;
  v.set_x(p.x());
  v.set_y(p.y());
  v.set_z(p.z());
  return v;
}

void AddBelief(const BeliefEntries& entries, google::protobuf::RepeatedPtrField<v1::CandidateProbability>* out) {
  for (const auto& [name, p] : entries) {
    v1::CandidateProbability* c = out->Add();
    c->set_candidate(name);
    c->set_probability(p);
  }
}

BeliefEntries Belief(const google::protobuf::RepeatedPtrField<v1::CandidateProbability>& in) {
  BeliefEntries out;
  for (const v1::CandidateProbability& c : in) out.emplace_back(c.candidate(), c.probability());
  return out;
}

Eigen::Vector3d Point(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }

std::vector<VertexObservation> Vertices(const google::protobuf::RepeatedPtrField<v1::ObservedVertex>& in,
                                        bool visible, const std::string& path) {
  std::vector<VertexObservation> out;
  for (int k = 0; k < in.size(); ++k) {
    VertexObservation v;
    v.id = in[k].id();
    v.X_WV = convert::PoseFromProto(in[k].pose(), path + "[" + std::to_string(k) + "].pose");
    v.visible = visible;
    out.push_back(std::move(v));
  }
  return out;
}

StopReason StopFromName(const std::string& name, const std::string& path) {
  std::string known;
  for (int k = 0; k <= static_cast<int>(StopReason::kWorldError); ++k) {
    const auto reason = static_cast<StopReason>(k);
    if (name == ToString(reason)) return reason;
    known += (k ? ", " : "") + std::string(ToString(reason));
  }
  throw InvalidArgument(path + ": \"" + name + "\": expected one of " + known);
}

}  // namespace

EpisodeResult EpisodeFromProto(const v1::Episode& msg, const std::string& path) {
  EpisodeResult r;
  r.success = msg.success();
  r.stop = StopFromName(msg.stop(), path + ".stop");
  r.reason = msg.reason();
  r.actions = static_cast<int>(msg.actions());
  r.replans = static_cast<int>(msg.replans());
  r.true_candidate = msg.true_candidate();
  r.final_belief = Belief(msg.final_belief());
  for (int k = 0; k < msg.steps_size(); ++k) {
    const v1::EpisodeStep& step = msg.steps(k);
    const std::string at = path + ".steps[" + std::to_string(k) + "]";
    StepRecord s;
    s.index = static_cast<int>(step.index());
    s.plan = static_cast<int>(step.plan());
    s.node = step.node();
    s.action = step.action();
    s.force = Point(step.force());
    s.X_W_hand = convert::PoseFromProto(step.commanded_hand(), at + ".commandedHand");
    s.observed = Vertices(step.observed(), true, at + ".observed");
    s.estimated = Vertices(step.estimated(), false, at + ".estimated");
    s.grasp_W = Point(step.grasp());
    s.matched = step.matched();
    s.replanned = step.replanned();
    s.match = step.match();
    s.update_vertices.assign(step.update_vertices().begin(), step.update_vertices().end());
    s.belief = Belief(step.belief());
    r.steps.push_back(std::move(s));
  }
  for (const v1::EpisodePlan& plan : msg.plans()) {
    PlanRecord p;
    p.step = static_cast<int>(plan.step());
    p.why = plan.why();
    p.status = plan.status();
    p.planning_ms = plan.planning_ms();
    p.expansions = plan.expansions();
    p.sim_calls = plan.sim_calls();
    p.solution_size = plan.solution_size();
    p.expected_cost = plan.expected_cost();
    p.believed = plan.believed();
    p.belief = Belief(plan.belief());
    r.plans.push_back(std::move(p));
  }
  r.grasp_start_W = Point(msg.grasp_start());
  for (const v1::EpisodeFit& fit : msg.fits()) {
    FitRecord f;
    f.step = static_cast<int>(fit.step());
    f.why = fit.why();
    f.model = fit.model();
    f.direction = Point(fit.direction());
    f.point = Point(fit.point());
    f.lower = fit.lower();
    f.upper = fit.upper();
    f.inliers = fit.inliers();
    f.rows = static_cast<int>(fit.rows());
    for (const v1::FitModelScore& m : fit.models()) {
      f.models.push_back({m.model(), m.fitted(), m.log_likelihood(), m.bic(), m.noise()});
    }
    f.added = Belief(fit.added());
    f.replaced.assign(fit.replaced().begin(), fit.replaced().end());
    r.fits.push_back(std::move(f));
  }
  return r;
}

v1::Episode EpisodeToProto(const EpisodeResult& r) {
  v1::Episode msg;
  msg.set_success(r.success);
  msg.set_stop(ToString(r.stop));
  msg.set_reason(r.reason);
  msg.set_actions(static_cast<std::uint32_t>(r.actions));
  msg.set_replans(static_cast<std::uint32_t>(r.replans));
  for (const PlanRecord& p : r.plans) msg.add_planning_ms(p.planning_ms);
  msg.set_true_candidate(r.true_candidate);
  AddBelief(r.final_belief, msg.mutable_final_belief());
  for (const StepRecord& s : r.steps) {
    v1::EpisodeStep* step = msg.add_steps();
    step->set_index(static_cast<std::uint32_t>(s.index));
    step->set_plan(static_cast<std::uint32_t>(s.plan));
    step->set_node(s.node);
    step->set_action(s.action);
    *step->mutable_force() = Vec(s.force);
    *step->mutable_commanded_hand() = convert::PoseToProto(s.X_W_hand);
    for (const VertexObservation& v : s.observed) {
      v1::ObservedVertex* o = step->add_observed();
      o->set_id(v.id);
      *o->mutable_pose() = convert::PoseToProto(v.X_WV);
    }
    for (const VertexObservation& v : s.estimated) {
      v1::ObservedVertex* o = step->add_estimated();
      o->set_id(v.id);
      *o->mutable_pose() = convert::PoseToProto(v.X_WV);
    }
    *step->mutable_grasp() = Vec(s.grasp_W);
    step->set_matched(s.matched);
    step->set_replanned(s.replanned);
    step->set_match(s.match);
    for (const std::string& id : s.update_vertices) step->add_update_vertices(id);
    AddBelief(s.belief, step->mutable_belief());
  }
  for (const PlanRecord& p : r.plans) {
    v1::EpisodePlan* plan = msg.add_plans();
    plan->set_step(static_cast<std::uint32_t>(p.step));
    plan->set_why(p.why);
    plan->set_status(p.status);
    plan->set_planning_ms(p.planning_ms);
    plan->set_expansions(p.expansions);
    plan->set_sim_calls(p.sim_calls);
    plan->set_solution_size(p.solution_size);
    plan->set_expected_cost(p.expected_cost);
    plan->set_believed(p.believed);
    AddBelief(p.belief, plan->mutable_belief());
  }
  *msg.mutable_grasp_start() = Vec(r.grasp_start_W);
  for (const FitRecord& f : r.fits) {
    v1::EpisodeFit* fit = msg.add_fits();
    fit->set_step(static_cast<std::uint32_t>(f.step));
    fit->set_why(f.why);
    fit->set_model(f.model);
    *fit->mutable_direction() = Vec(f.direction);
    *fit->mutable_point() = Vec(f.point);
    fit->set_lower(f.lower);
    fit->set_upper(f.upper);
    fit->set_inliers(f.inliers);
    fit->set_rows(static_cast<std::uint32_t>(f.rows));
    for (const FitScore& m : f.models) {
      v1::FitModelScore* score = fit->add_models();
      score->set_model(m.model);
      score->set_fitted(m.fitted);
      // JSON has no infinity: a model that was not fitted scores 0.
      score->set_log_likelihood(m.fitted ? m.log_likelihood : 0.0);
      score->set_bic(m.fitted ? m.bic : 0.0);
      score->set_noise(m.noise);
    }
    AddBelief(f.added, fit->mutable_added());
    for (const std::string& c : f.replaced) fit->add_replaced(c);
  }
  return msg;
}

std::string EpisodeToJson(const EpisodeResult& result) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  // success = false, replans = 0 and the like are facts of the episode: print them.
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = false;
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(EpisodeToProto(result), &json, options);
  if (!status.ok()) throw std::runtime_error("episode.json: " + status.ToString());
  return json;
}

}  // namespace gkplan::executive
