// SPDX-License-Identifier: Apache-2.0
// `gkplan scenario NAME`: a bundled object as a PlanRequest JSON (and, with
// --world-out, its simulated world); `gkplan world FILE`: check a world file.
#include <algorithm>
#include <iostream>
#include <memory>
#include <sstream>

#include "client/cli.h"
#include "core/util/format.h"
#include "proto/convert/world.h"

namespace gkplan::client {
namespace {

struct ScenarioArgs {
  std::string name;
  std::uint64_t seed = 0;
  bool truth = false;
  bool list = false;
  std::string out;
  std::string world_out;
};

struct WorldArgs {
  std::string file;
};

std::string KnownNames() {
  std::string names;
  for (const std::string& name : ScenarioNames()) names += (names.empty() ? "" : ", ") + name;
  return names;
}

std::string ListScenarios() {
  std::size_t width = 0;
  for (const std::string& name : ScenarioNames()) width = std::max(width, name.size());
  std::ostringstream out;
  for (const std::string& name : ScenarioNames()) {
    out << name << std::string(width + 2 - name.size(), ' ') << MakeScenario(name).description
        << '\n';
  }
  return out.str();
}

void WriteScenario(const ScenarioArgs& args) {
  Scenario scenario = MakeScenario(args.name, args.seed);
  if (scenario.truth >= scenario.problem.candidates.size()) {
    throw std::logic_error(Format("scenario {}: truth index out of range", args.name));
  }
  const std::string truth_name = scenario.problem.candidates[scenario.truth].name;
  if (args.truth) {
    Mechanism truth = scenario.problem.candidates[scenario.truth];
    scenario.problem.candidates = {std::move(truth)};
    scenario.problem.belief = {1.0};
  }
  v1::PlanRequest request;
  *request.mutable_problem() = convert::ToProto(scenario.problem);
  request.set_request_id(Format("{}-seed{}{}", args.name, args.seed, args.truth ? "-truth" : ""));
  WriteOutput(args.out, convert::ToJson(request));
  if (!args.world_out.empty()) {
    const WorldSpec world = MakeWorld(MakeScenario(args.name, args.seed));
    WriteOutput(args.world_out, convert::ToJson(convert::WorldToProto(world)));
  }
  std::cerr << "scenario " << args.name << " (seed " << args.seed << "): true candidate "
            << scenario.truth << " '" << truth_name << "'"
            << (args.truth ? ", the only candidate written" : "") << '\n';
}

/// Reads and validates a world file; one line on stdout describes it.
void CheckWorld(const WorldArgs& args) {
  v1::World msg;
  ReadMessage(args.file, &msg);
  WorldSpec world;
  try {
    world = convert::WorldFromProto(msg, "world");
  } catch (const InvalidArgument& e) {
    throw CliError(kExitBadInput, Format("{}: {}", args.file == "-" ? "<stdin>" : args.file, e.what()));
  }
  WriteOutput("", Format("world '{}': {} vertices, truth '{}' ({} edges), {} boxes, {} markers, grasp '{}'",
                         world.name, world.vertices.size(), world.truth.name, world.truth.edges.size(),
                         world.boxes.size(), world.markers.size(), world.grasp_vertex));
}

}  // namespace

void RegisterScenarioCommands(CLI::App& app, CliContext& ctx) {
  auto args = std::make_shared<ScenarioArgs>();
  CLI::App* command =
      app.add_subcommand("scenario", "Write the PlanRequest JSON of a bundled scenario");
  command->add_option("name", args->name, "Scenario name (see --list)");
  command->add_option("--seed", args->seed, "Seed for marker placement and the true mechanism");
  command->add_flag("--truth", args->truth,
                    "Keep only the true mechanism as the single candidate (belief [1])");
  command->add_flag("--list", args->list, "List the scenarios with their descriptions");
  command->add_option("--out", args->out, "Write the JSON here instead of stdout");
  command->add_option("--world-out", args->world_out,
                      "Also write the scenario's world (gkplan.v1.World JSON, the true mechanism drawn by --seed) "
                      "to this file (docs/worlds.md)");
  AddBackendOptions(command, ctx);
  command->callback([args] {
    if (args->list) {
      WriteOutput("", ListScenarios());
      return;
    }
    if (args->name.empty()) {
      throw CliError(kExitBadInput,
                     Format("scenario: give a scenario NAME or --list (known: {})", KnownNames()));
    }
    WriteScenario(*args);
  });

  auto world_args = std::make_shared<WorldArgs>();
  CLI::App* world = app.add_subcommand("world", "Check a world file (gkplan.v1.World JSON, docs/worlds.md)");
  world->add_option("file", world_args->file, "The world file ('-' = stdin)")->required();
  world->callback([world_args] { CheckWorld(*world_args); });
}

}  // namespace gkplan::client
