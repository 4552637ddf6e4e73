// SPDX-License-Identifier: Apache-2.0
// `gkplan fit-model --track FILE`: articulation models fitted to a pose track,
// chosen by BIC (core/fit/fit.h, docs/fit.md), printed as JSON; and
// `gkplan unmodelled-world NAME --seed S`: the worlds whose mechanism
// perception does not propose (core/scenarios/unmodelled.h, docs/worlds.md).
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <memory>
#include <sstream>

#include "client/cli.h"
#include "core/fit/fit.h"
#include "core/scenarios/unmodelled.h"
#include "core/util/format.h"
#include "proto/convert/world.h"

namespace gkplan::client {
namespace {

struct WorldVariantArgs {
  std::string name;
  std::uint64_t seed = 1;
  std::string out;
};

struct FitArgs {
  std::string track;
  std::string format = "tum";
  std::string out;
};

google::protobuf::Value Number(double v) {
  google::protobuf::Value value;
  value.set_number_value(v);
  return value;
}

google::protobuf::Value List(std::initializer_list<double> values) {
  google::protobuf::Value value;
  for (double v : values) *value.mutable_list_value()->add_values() = Number(v);
  return value;
}

google::protobuf::Value Vector(const Eigen::Vector3d& v) { return List({v.x(), v.y(), v.z()}); }

google::protobuf::Value Text(const std::string& s) {
  google::protobuf::Value value;
  value.set_string_value(s);
  return value;
}

/// {"model", "axis": {"direction", "point"}, "range", "inliers", "models": [...]}.
std::string FitToJson(const fit::FitResult& r) {
  const fit::ModelFit& best = r.best();
  google::protobuf::Struct out;
  auto& f = *out.mutable_fields();
  f["model"] = Text(fit::ToString(r.model));
  google::protobuf::Value axis;
  (*axis.mutable_struct_value()->mutable_fields())["direction"] = Vector(best.direction);
  (*axis.mutable_struct_value()->mutable_fields())["point"] = Vector(best.point);
  f["axis"] = axis;
  f["range"] = List({best.lower, best.upper});
  f["inliers"] = Number(best.inliers);
  f["rows"] = Number(r.rows);
  if (r.model == fit::ModelType::kRevolute) f["radius"] = Number(best.radius);
  google::protobuf::Value models;
  for (const fit::ModelFit& m : r.models) {
    google::protobuf::Value entry;
    auto& e = *entry.mutable_struct_value()->mutable_fields();
    e["model"] = Text(fit::ToString(m.type));
    e["fitted"] = [&] {
      google::protobuf::Value v;
      v.set_bool_value(m.fitted);
      return v;
    }();
    // JSON has no infinity: a model that could not be fitted has null values.
    const auto finite = [](double v) {
      google::protobuf::Value out;
      if (std::isfinite(v)) {
        out.set_number_value(v);
      } else {
        out.set_null_value(google::protobuf::NULL_VALUE);
      }
      return out;
    };
    e["log_likelihood"] = finite(m.log_likelihood);
    e["bic"] = finite(m.bic);
    e["noise"] = Number(m.position_noise);
    if (m.orientation_noise > 0.0) e["orientation_noise"] = Number(m.orientation_noise);
    e["inliers"] = Number(m.inliers);
    *models.mutable_list_value()->add_values() = entry;
  }
  f["models"] = models;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(out, &json, options);
  return json;
}

}  // namespace

void RegisterFitCommands(CLI::App& app, CliContext& /*ctx*/) {
  auto args = std::make_shared<FitArgs>();
  CLI::App* command = app.add_subcommand(
      "fit-model",
      "Fit rigid, prismatic and revolute models to a pose track (TUM articulation rows: x y z [qx qy qz qw] ...) "
      "and print the BIC choice as JSON");
  command->add_option("--track", args->track, "Track file, one row per line (- = stdin)")->required();
  command->add_option("--format", args->format, "xyz (positions), xyzq (poses) or tum (poses when 7+ columns)")
      ->check(CLI::IsMember({"xyz", "xyzq", "tum"}));
  command->add_option("--out", args->out, "Write the JSON here instead of stdout");
  command->callback([args] {
    const std::string name = args->track == "-" ? "<stdin>" : args->track;
    std::istringstream in(ReadInput(args->track));
    fit::Track track;
    try {
      track = fit::ReadTrack(in, args->format, name);
    } catch (const InvalidArgument& e) {
      throw CliError(kExitBadInput, e.what());
    }
    fit::FitResult result;
    try {
      result = fit::FitArticulation(track);
    } catch (const InvalidArgument& e) {
      const int last = track.lines.empty() ? 0 : track.lines.back();
      throw CliError(kExitBadInput, Format("{}: line {}: {}", name, last, e.what()));
    }
    WriteOutput(args->out, FitToJson(result) + "\n");
  });

  auto world_args = std::make_shared<WorldVariantArgs>();
  std::string names;
  for (const std::string& n : UnmodelledWorldNames()) names += (names.empty() ? "" : ", ") + n;
  CLI::App* world = app.add_subcommand(
      "unmodelled-world",
      Format("Write a world whose true mechanism perception does not propose (gkplan.v1.World JSON): {}", names));
  world->add_option("name", world_args->name, "The world's name")->required();
  world->add_option("--seed", world_args->seed, "Scenario seed (hinge side, tag layout) and camera noise seed");
  world->add_option("--out", world_args->out, "Write the world here instead of stdout");
  world->callback([world_args] {
    WriteOutput(world_args->out,
                convert::ToJson(convert::WorldToProto(MakeUnmodelledWorld(world_args->name, world_args->seed))));
  });
}

}  // namespace gkplan::client
