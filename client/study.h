// SPDX-License-Identifier: Apache-2.0
// `gkplan study`: the efficiency study (docs/study.md). In
// gkplan_client_study, which links the simulated world and perception, so
// that gkplan_client does not.
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace gkplan::client {

struct CliContext;

/// `study --object NAME[,NAME...] [--trials N] [--seed S] [--strategies ...]
/// [--out DIR] [--server ADDR] [--stack]`: exit 0 when the study ran (its
/// episodes may fail; that is a result), 2 for bad input naming the flag.
void RegisterStudyCommand(CLI::App& app, CliContext& ctx);

}  // namespace gkplan::client
