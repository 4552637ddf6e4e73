// SPDX-License-Identifier: Apache-2.0
// gkplan: plan, simulate and update beliefs in-process or against
// gkplan-server, write bundled scenarios, render policies.
#include "bullet/mechanism_world.h"
#include "client/cli.h"
#include "client/episode.h"
#include "core/util/allocator.h"
#include "client/remote.h"
#include "client/render.h"
#ifdef GKPLAN_HAVE_STUDY
#include "client/study.h"
#endif
#include "client/topics.h"

int main(int argc, char** argv) {
  // bench-server plans in a loop in this process, as gkplan-server does.
  gkplan::KeepFreedMemoryForReuse();
  gkplan::bullet::RegisterBulletBackend();  // options.sim = BULLET
  CLI::App app{"gkplan: task-oriented planning for articulated mechanisms"};
  gkplan::client::CliContext ctx;
  // One line per command family; each lives in its own client/*_commands.cc.
  gkplan::client::RegisterPlanCommands(app, ctx);
  gkplan::client::RegisterScenarioCommands(app, ctx);
  gkplan::client::RegisterShowCommands(app, ctx);
  gkplan::client::RegisterCheckCommands(app, ctx);  // check-policy
  gkplan::client::RegisterRenderCommands(app, ctx);
  gkplan::client::RegisterRecordReplayCommands(app, ctx);  // record, replay
  gkplan::client::RegisterBenchServerCommand(app, ctx);
  gkplan::client::RegisterTopicsCommands(app, ctx);  // topics list, topics echo (DDS)
  gkplan::client::RegisterEpisodeCommand(app, ctx);  // episode: the whole system on this machine
  gkplan::client::RegisterFitCommands(app, ctx);  // fit-model: articulation models from a track
#ifdef GKPLAN_HAVE_STUDY
  gkplan::client::RegisterStudyCommand(app, ctx);  // study: the efficiency study (docs/study.md)
#endif
  return gkplan::client::RunCli(app, ctx, argc, argv);
}
