// SPDX-License-Identifier: Apache-2.0
// `gkplan plan`, `gkplan simulate`, `gkplan update-belief`: one request JSON
// in, the response JSON out, through the chosen backend.
#include <memory>

#include "client/cli.h"

namespace gkplan::client {
namespace {

struct RequestFiles {
  std::string request;  ///< request JSON, `-` = stdin
  std::string out;      ///< response JSON, empty = stdout
};

/// Registers `name`: read a `Request`, send it with `call`, print the `Response`.
template <typename Request, typename Response, typename Call>
void AddRpcCommand(CLI::App& app, CliContext& ctx, const std::string& name,
                   const std::string& description, Call call) {
  auto files = std::make_shared<RequestFiles>();
  CLI::App* command = app.add_subcommand(name, description);
  command->add_option("--request", files->request, "Request JSON file (- = stdin)")->required();
  command->add_option("--out", files->out, "Write the response JSON here instead of stdout");
  AddBackendOptions(command, ctx);
  command->callback([&ctx, files, call] {
    Request request;
    ReadMessage(files->request, &request);
    const std::unique_ptr<PlannerBackend> backend = MakeBackend(ctx.backend);
    Response response;
    CheckStatus(call(*backend, request, &response), files->request);
    WriteOutput(files->out, convert::ToJson(response));
  });
}

}  // namespace

void RegisterPlanCommands(CLI::App& app, CliContext& ctx) {
  AddRpcCommand<v1::PlanRequest, v1::PlanResponse>(
      app, ctx, "plan", "Plan a policy: PlanRequest JSON in, PlanResponse JSON out",
      [](PlannerBackend& backend, const v1::PlanRequest& request, v1::PlanResponse* response) {
        return backend.Plan(request, response);
      });
  AddRpcCommand<v1::SimulateRequest, v1::SimulateResponse>(
      app, ctx, "simulate",
      "SIM(x, theta, a) for one candidate: SimulateRequest JSON in, SimulateResponse JSON out",
      [](PlannerBackend& backend, const v1::SimulateRequest& request,
         v1::SimulateResponse* response) { return backend.Simulate(request, response); });
  AddRpcCommand<v1::UpdateBeliefRequest, v1::UpdateBeliefResponse>(
      app, ctx, "update-belief",
      "Belief after an observation (Eq. 4): UpdateBeliefRequest JSON in, "
      "UpdateBeliefResponse JSON out",
      [](PlannerBackend& backend, const v1::UpdateBeliefRequest& request,
         v1::UpdateBeliefResponse* response) { return backend.UpdateBelief(request, response); });
}

}  // namespace gkplan::client
