// SPDX-License-Identifier: Apache-2.0
// gkplan-server: parses flags and calls RunServer.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "bullet/mechanism_world.h"
#include "core/util/allocator.h"
#include "server/server.h"

int main(int argc, char** argv) {
  gkplan::KeepFreedMemoryForReuse();
  gkplan::bullet::RegisterBulletBackend();  // options.sim = BULLET
  gkplan::server::ServerConfig config;
  auto& limits = config.limits;
  long long default_budget_ms = config.default_budget.count();
  long long answer_margin_ms = config.answer_margin.count();
  long long drain_ms = config.drain_timeout.count();
  long long cancel_poll_ms = config.cancel_poll.count();
  long long shutdown_delay_ms = config.shutdown_delay.count();

  CLI::App app{"gkplan-server: the stateless gkplan.v1.Planner gRPC service"};
  app.add_option("--listen", config.listen, "ADDR:PORT to listen on; port 0 picks a free one")
      ->capture_default_str();
  app.add_option("--health-listen", config.health_listen,
                 "ADDR:PORT of a plaintext port serving grpc.health.v1.Health only (for probes and "
                 "load balancers; no TLS, no tokens); port 0 picks a free one");
  app.add_option("--workers", config.workers, "planning threads; 0 = one per core")
      ->capture_default_str();
  app.add_option("--max-queue", config.max_queue,
                 "requests accepted beyond the busy workers; past it RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--default-budget-ms", default_budget_ms,
                 "planning budget of a request without a deadline [ms]")
      ->capture_default_str();
  app.add_option("--answer-margin-ms", answer_margin_ms,
                 "a search with a client deadline stops up to this long before it (at most 10 % of "
                 "the time left) to build and send its best policy so far [ms]")
      ->capture_default_str();
  app.add_option("--drain-ms", drain_ms, "on SIGTERM, wait this long for in-flight requests [ms]")
      ->capture_default_str();
  app.add_option("--shutdown-delay-ms", shutdown_delay_ms,
                 "on SIGTERM, keep accepting calls this long with health NOT_SERVING, so load "
                 "balancers move traffic away first [ms]")
      ->capture_default_str();
  app.add_option("--cancel-poll-ms", cancel_poll_ms, "how often cancellation is checked [ms]")
      ->capture_default_str();
  app.add_option("--inline-max-sim-calls", config.inline_max_sim_calls,
                 "requests bounded by this many SIM calls run on gRPC's thread; 0 = none")
      ->capture_default_str();
  app.add_option("--max-message-bytes", limits.max_message_bytes,
                 "largest request message [bytes]")
      ->capture_default_str();
  app.add_option("--max-vertices", limits.max_vertices, "vertices per problem")
      ->capture_default_str();
  app.add_option("--max-candidates", limits.max_candidates, "candidate mechanisms (at most 64)")
      ->capture_default_str();
  app.add_option("--max-edges", limits.max_edges, "edges summed over all candidates")
      ->capture_default_str();
  app.add_option("--max-actions", limits.max_actions, "forces in the action set")
      ->capture_default_str();
  app.add_option("--max-expansions", limits.max_expansions,
                 "belief-state expansions per Plan (also the cap of max_expansions = 0)")
      ->capture_default_str();
  app.add_option("--tls-cert", config.tls_cert, "server certificate chain (PEM); enables TLS")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", config.tls_key, "server private key (PEM)")->check(CLI::ExistingFile);
  app.add_option("--client-ca", config.client_ca,
                 "CA bundle (PEM) that client certificates must chain to; enables mutual TLS")
      ->check(CLI::ExistingFile);
  app.add_option("--tokens", config.tokens_file,
                 "bearer tokens, one a line: TOKEN or ROBOT-NAME TOKEN (needs TLS)")
      ->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);

  config.default_budget = std::chrono::milliseconds(default_budget_ms);
  config.answer_margin = std::chrono::milliseconds(answer_margin_ms);
  config.drain_timeout = std::chrono::milliseconds(drain_ms);
  config.cancel_poll = std::chrono::milliseconds(cancel_poll_ms);
  config.shutdown_delay = std::chrono::milliseconds(shutdown_delay_ms);
  try {
    return gkplan::server::RunServer(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gkplan-server: %s\n", e.what());
    return 2;
  }
}
