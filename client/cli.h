// SPDX-License-Identifier: Apache-2.0
// Shared plumbing of the gkplan CLI: the context every subcommand sees, the
// common backend flags, file I/O, and the mapping of failures to exit codes
// (0 ok, 1 a backend error status `CODE: message`, 2 bad input: a missing
// file, bad JSON, an invalid problem, a usage error).
#pragma once

#include <CLI/CLI.hpp>
#include <grpcpp/support/status.h>

#include <atomic>
#include <stdexcept>
#include <string>

#include "client/backend.h"
#include "proto/convert/convert.h"

namespace gkplan::client {

inline constexpr int kExitBackendError = 1;
inline constexpr int kExitBadInput = 2;
/// `check-policy`: the policy breaks an invariant (convert::CheckPolicy).
inline constexpr int kExitPolicyViolation = 1;

/// What the subcommands share. Outlives the parse.
struct CliContext {
  BackendOptions backend;
  /// Set by SIGINT while a command runs; `backend.cancel` points here.
  std::atomic<bool> cancel{false};
};

/// A failure that ends the CLI with `exit_code` and the one-line `what()`
/// on stderr.
class CliError : public std::runtime_error {
 public:
  CliError(int exit_code, const std::string& message)
      : std::runtime_error(message), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

/// Adds `--server ADDR` (repeatable), `--timeout S`, `--tls-ca`, `--tls-cert`,
/// `--tls-key` and `--token-file` to `command`, stored in `ctx.backend`.
void AddBackendOptions(CLI::App* command, CliContext& ctx);

/// The whole of `file` (`-` = stdin).
/// @throws CliError (exit 2) naming the file when it cannot be read.
std::string ReadInput(const std::string& file);

/// Writes `text` to `file` (empty or `-` = stdout).
/// @throws CliError (exit 2) naming the file when it cannot be written.
void WriteOutput(const std::string& file, const std::string& text);

/// `relative` (a path inside the source tree, e.g.
/// "deploy/robots/pr2_arm.urdf") next to this binary (build/bin -> the
/// repository, or one level up), in the source tree it was built from, or
/// under the current directory; empty when none exists.
std::string FindRepoFile(const std::string& relative);

/// Parses `file` (`-` = stdin) as the protobuf JSON of `msg`.
/// @throws CliError (exit 2) naming the file and the parser's message.
void ReadMessage(const std::string& file, google::protobuf::Message* msg);

using convert::StatusCodeName;

/// Nothing for OK. INVALID_ARGUMENT is bad input: CliError (exit 2)
/// `file: message`; any other status CliError (exit 1) `CODE: message`.
void CheckStatus(const grpc::Status& status, const std::string& file);

/// Parses `argv`, runs the chosen subcommand and returns the exit code. Every
/// exception ends as an exit code and one line on stderr; SIGINT cancels a
/// running plan.
int RunCli(CLI::App& app, CliContext& ctx, int argc, char** argv);

/// `plan`, `simulate`, `update-belief`.
void RegisterPlanCommands(CLI::App& app, CliContext& ctx);
/// `scenario NAME` and `scenario --list`.
void RegisterScenarioCommands(CLI::App& app, CliContext& ctx);
/// `show FILE`: a human-readable policy summary.
void RegisterShowCommands(CLI::App& app, CliContext& ctx);
/// `check-policy FILE --request REQUEST`: exit 0 when well formed, 1 with the
/// first violation, 2 for a bad file.
void RegisterCheckCommands(CLI::App& app, CliContext& ctx);
/// `fit-model --track FILE`: articulation models fitted to a track (client/fit_commands.cc).
void RegisterFitCommands(CLI::App& app, CliContext& ctx);

}  // namespace gkplan::client
