// SPDX-License-Identifier: Apache-2.0
// `gkplan check-policy FILE --request REQUEST`: is a PlanResponse a
// well-formed answer to its request (convert::CheckPolicy)?
#include <memory>

#include "client/cli.h"
#include "core/util/format.h"
#include "proto/convert/policy_check.h"

namespace gkplan::client {
namespace {

struct CheckArgs {
  std::string response;
  std::string request;
};

}  // namespace

void RegisterCheckCommands(CLI::App& app, CliContext& /*ctx*/) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* command = app.add_subcommand(
      "check-policy",
      "Check that a PlanResponse JSON is a well-formed answer to its PlanRequest: exit 0, or 1 with the first "
      "violation");
  command->add_option("file", args->response, "PlanResponse JSON file (- = stdin)")->required();
  command->add_option("--request", args->request, "The PlanRequest JSON it answers")->required();
  command->callback([args] {
    v1::PlanResponse response;
    ReadMessage(args->response, &response);
    v1::PlanRequest request;
    ReadMessage(args->request, &request);
    std::string violation;
    try {
      violation = convert::CheckPolicy(request.problem(), response);
    } catch (const InvalidArgument& e) {
      throw CliError(kExitBadInput, Format("{}: {}", args->request, e.what()));
    }
    const std::string name = args->response == "-" ? "<stdin>" : args->response;
    if (!violation.empty()) throw CliError(kExitPolicyViolation, Format("{}: {}", name, violation));
    WriteOutput("", Format("{}: well formed ({}, {} nodes)", name, v1::PlanStatus_Name(response.status()),
                           response.policy().nodes_size()));
  });
}

}  // namespace gkplan::client
