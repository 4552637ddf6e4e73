// SPDX-License-Identifier: Apache-2.0
// The service runs on gRPC's callback API: a handler only checks limits and
// hands the call to our own WorkerPool, so the number of planning threads is
// fixed (one per core by default) and the queue in front of them is bounded;
// a call beyond it is refused with RESOURCE_EXHAUSTED at once. (A sync server
// would park one gRPC thread per waiting call and hide the queue inside gRPC's
// thread manager, where it can neither be bounded nor reported.) Cancellation
// reaches the solver through a CancelWatcher that polls IsCancelled() and sets
// the call's atomic flag, which Termination reads. The request deadline goes
// into Termination a margin early (SolverDeadline), so that the best policy so
// far, with status BUDGET_EXHAUSTED, reaches the client before its deadline:
// the same answer `gkplan plan --timeout` gives in-process.
#include "server/server.h"

#include <fmt/format.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>
#include <signal.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "proto/convert/convert.h"
#include "server/auth.h"
#include "server/executor.h"
#include "server/health_port.h"
#include "server/limits.h"

namespace gkplan::server {
namespace {

using Clock = std::chrono::steady_clock;

std::string ReadFile(const std::string& path, const char* flag) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument(fmt::format("--{} {}: cannot be read", flag, path));
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

/// What the log line reports of a finished Plan.
struct Summary {
  std::uint64_t expansions = 0;
  std::uint32_t solution_size = 0;
};

class PlannerService final : public v1::Planner::CallbackService {
 public:
  PlannerService(const ServerConfig& config, std::shared_ptr<spdlog::logger> log)
      : config_(config),
        log_(std::move(log)),
        watcher_(config.cancel_poll),
        pool_(config.workers != 0 ? config.workers : std::max(1u, std::thread::hardware_concurrency()),
              config.max_queue) {}

  unsigned workers() const { return pool_.workers(); }

  grpc::ServerUnaryReactor* Plan(grpc::CallbackServerContext* context,
                                 const v1::PlanRequest* request,
                                 v1::PlanResponse* response) override {
    return Dispatch(
        context, "Plan", request->request_id(), CheckLimits(*request, config_.limits), PlanWork(*request),
        [request, response](const Termination& termination) {
          return convert::HandlePlan(*request, termination, response);
        },
        [response] {
          return Summary{response->stats().expansions(), response->stats().solution_size()};
        });
  }

  grpc::ServerUnaryReactor* UpdateBelief(grpc::CallbackServerContext* context,
                                         const v1::UpdateBeliefRequest* request,
                                         v1::UpdateBeliefResponse* response) override {
    return Dispatch(
        context, "UpdateBelief", "", CheckLimits(*request, config_.limits),
        static_cast<std::uint64_t>(request->problem().candidates_size()),
        [request, response](const Termination&) {
          return convert::HandleUpdateBelief(*request, response);
        },
        [] { return Summary{}; });
  }

  grpc::ServerUnaryReactor* Simulate(grpc::CallbackServerContext* context,
                                     const v1::SimulateRequest* request,
                                     v1::SimulateResponse* response) override {
    return Dispatch(
        context, "Simulate", "", CheckLimits(*request, config_.limits), 1,
        [request, response](const Termination&) {
          return convert::HandleSimulate(*request, response);
        },
        [] { return Summary{}; });
  }

 private:
  using Work = std::function<grpc::Status(const Termination&)>;

  struct Call {
    std::shared_ptr<WatchedCall> watched;
    grpc::ServerUnaryReactor* reactor = nullptr;
    const char* rpc = "";
    std::string id;
    std::string peer;
    std::string robot;
    Clock::time_point start;
    Clock::time_point deadline;  ///< the client's, or set when planning starts
    Clock::time_point solver_deadline;  ///< the client's less SolverDeadline's margin
    bool client_deadline = false;
  };

  /// The most SIM calls a Plan may make: its expansion cap (the request's,
  /// or the server's when it sets none) × candidates × actions; each expansion
  /// simulates at most every action for every candidate of its belief.
  std::uint64_t PlanWork(const v1::PlanRequest& request) const {
    const auto& problem = request.problem();
    const std::uint64_t cap = problem.options().max_expansions() != 0
                                  ? std::min(problem.options().max_expansions(), config_.limits.max_expansions)
                                  : config_.limits.max_expansions;
    const std::uint64_t actions = problem.actions().forces_size() > 0
                                      ? static_cast<std::uint64_t>(problem.actions().forces_size())
                                      : (problem.actions().sphere_samples() != 0 ? problem.actions().sphere_samples()
                                                                                 : ActionSet{}.sphere_samples);
    return cap * static_cast<std::uint64_t>(std::max(problem.candidates_size(), 1)) * std::max<std::uint64_t>(actions, 1);
  }

  /// `work`: the most SIM calls the request may make; at most
  /// `inline_max_sim_calls`, it runs inline (RunInline) when a worker slot is
  /// free, else it goes through the pool like any other.
  grpc::ServerUnaryReactor* Dispatch(grpc::CallbackServerContext* context, const char* rpc,
                                     const std::string& request_id, grpc::Status precheck,
                                     std::uint64_t work_bound, Work work, std::function<Summary()> summary) {
    auto call = std::make_shared<Call>();
    call->start = Clock::now();
    call->reactor = context->DefaultReactor();
    call->rpc = rpc;
    call->id = request_id.empty() ? fmt::format("#{}", ++sequence_) : request_id;
    call->peer = context->peer();
    if (const auto robot = context->auth_context()->FindPropertyValues(kRobotProperty);
        !robot.empty()) {
      call->robot.assign(robot.front().data(), robot.front().size());
    }
    // The deadline arrives as a system_clock time; the solver measures steady_clock.
    const auto deadline = context->deadline();
    call->client_deadline = deadline != std::chrono::system_clock::time_point::max();
    if (call->client_deadline) {
      call->deadline = call->start + std::chrono::duration_cast<Clock::duration>(
                                         deadline - std::chrono::system_clock::now());
      call->solver_deadline = SolverDeadline(call->start, call->deadline, config_.answer_margin);
    }

    if (!precheck.ok()) {
      Finish(*call, precheck, {});
      return call->reactor;
    }
    call->watched = std::make_shared<WatchedCall>(context);
    // Small requests run here, on gRPC's callback thread, in one of the
    // workers' slots: no hand-off to a pool thread and back. They take about
    // a millisecond at most, so they are not watched for cancellation while
    // they run; a call cancelled before is answered CANCELLED.
    // Not with a short deadline: an inline answer cut by it missed the
    // client's deadline in tests/integration (the reply waits for gRPC's thread).
    const bool roomy = !call->client_deadline || call->deadline - call->start > std::chrono::seconds(1);
    if (roomy && work_bound <= config_.inline_max_sim_calls &&
        pool_.TryRunInline([&] {
          call->watched->cancel.store(context->IsCancelled());
          Run(*call, work, summary);
        })) {
      return call->reactor;
    }
    watcher_.Add(call->watched);
    auto job = [this, call, work = std::move(work), summary = std::move(summary)] {
      Run(*call, work, summary);
    };
    if (!pool_.TrySubmit(std::move(job))) {
      watcher_.Remove(call->watched.get());
      Finish(*call,
             {grpc::StatusCode::RESOURCE_EXHAUSTED,
              fmt::format("server busy: {} workers and {} queued requests in use (--workers = {}, "
                          "--max-queue = {})",
                          pool_.workers(), pool_.max_queue(), pool_.workers(), pool_.max_queue())},
             {});
    }
    return call->reactor;
  }

  void Run(Call& call, const Work& work, const std::function<Summary()>& summary) {
    grpc::Status status;
    Summary done;
    // The deadline first: once it passes, gRPC reports the call as cancelled too.
    if (call.client_deadline && Clock::now() >= call.deadline) {
      status = {grpc::StatusCode::DEADLINE_EXCEEDED, "deadline passed while queued"};
    } else if (call.watched->cancel.load()) {
      status = {grpc::StatusCode::CANCELLED, "cancelled by the client before planning started"};
    } else {
      // Without a client deadline the budget counts planning time, not time queued.
      if (!call.client_deadline) {
        call.deadline = Clock::now() + config_.default_budget;
        call.solver_deadline = call.deadline;
      }
      const Termination termination = Termination()
                                          .WithDeadline(call.solver_deadline)
                                          .WithCancelFlag(&call.watched->cancel)
                                          .WithMaxExpansions(config_.limits.max_expansions);
      try {
        status = work(termination);
        done = summary();
      } catch (const std::exception& e) {
        // The handlers report bad input as a status; anything thrown is our bug,
        // and must not take the server down with it.
        log_->error("rpc={} id={} internal error: {}", call.rpc, call.id, e.what());
        status = {grpc::StatusCode::INTERNAL, fmt::format("internal error: {}", e.what())};
      }
      if (call.client_deadline && Clock::now() >= call.deadline) {
        status = {grpc::StatusCode::DEADLINE_EXCEEDED, "deadline exceeded while planning"};
      } else if (call.watched->cancel.load()) {
        status = {grpc::StatusCode::CANCELLED, "cancelled by the client"};
      }
    }
    watcher_.Remove(call.watched.get());  // a no-op for an inline call, never added
    Finish(call, status, done);
  }

  void Finish(const Call& call, const grpc::Status& status, const Summary& summary) {
    const double ms =
        std::chrono::duration<double, std::milli>(Clock::now() - call.start).count();
    log_->info("rpc={} id={} peer={} robot={} status={} ms={:.3f} expansions={} solution={}{}",
               call.rpc, call.id, call.peer, call.robot.empty() ? "-" : call.robot,
               convert::StatusCodeName(status.error_code()), ms, summary.expansions, summary.solution_size,
               status.ok() ? std::string() : fmt::format(" message=\"{}\"", status.error_message()));
    call.reactor->Finish(status);
  }



  const ServerConfig config_;
  std::shared_ptr<spdlog::logger> log_;
  std::atomic<std::uint64_t> sequence_{0};
  // Destroyed in reverse: the pool drains (its jobs use the watcher) first.
  CancelWatcher watcher_;
  WorkerPool pool_;
};

std::shared_ptr<grpc::ServerCredentials> MakeCredentials(const ServerConfig& config) {
  std::shared_ptr<grpc::ServerCredentials> credentials;
  if (config.tls_cert.empty()) {
    credentials = grpc::InsecureServerCredentials();
  } else {
    grpc::SslServerCredentialsOptions options(
        config.client_ca.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                 : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
    options.pem_key_cert_pairs.push_back(
        {ReadFile(config.tls_key, "tls-key"), ReadFile(config.tls_cert, "tls-cert")});
    if (!config.client_ca.empty()) options.pem_root_certs = ReadFile(config.client_ca, "client-ca");
    credentials = grpc::SslServerCredentials(options);
  }
  if (!config.tokens_file.empty()) {
    credentials->SetAuthMetadataProcessor(
        std::make_shared<TokenAuthProcessor>(LoadTokens(config.tokens_file)));
  }
  return credentials;
}

/// "HOST:PORT" -> "HOST"; "[::1]:0" -> "[::1]".
std::string HostOf(const std::string& address) {
  const auto colon = address.rfind(':');
  return colon == std::string::npos ? address : address.substr(0, colon);
}

}  // namespace

void ValidateConfig(const ServerConfig& config) {
  if (config.limits.max_candidates > kMaxCandidates) {
    throw InvalidArgument(fmt::format("--max-candidates = {}: at most {} (the belief bitset)",
                                      config.limits.max_candidates, kMaxCandidates));
  }
  if (config.limits.max_message_bytes == 0 ||
      config.limits.max_message_bytes > static_cast<std::size_t>(INT32_MAX)) {
    throw InvalidArgument(fmt::format("--max-message-bytes = {}: expected 1 to {}",
                                      config.limits.max_message_bytes, INT32_MAX));
  }
  if (config.tls_cert.empty() != config.tls_key.empty()) {
    throw InvalidArgument("--tls-cert and --tls-key: give both or neither");
  }
  if (!config.client_ca.empty() && config.tls_cert.empty()) {
    throw InvalidArgument(fmt::format("--client-ca {}: mutual TLS needs --tls-cert and --tls-key",
                                      config.client_ca));
  }
  if (!config.tokens_file.empty() && config.tls_cert.empty()) {
    throw InvalidArgument(fmt::format(
        "--tokens {}: bearer tokens need TLS (--tls-cert, --tls-key); over plaintext they leak",
        config.tokens_file));
  }
  if (config.default_budget.count() <= 0) {
    throw InvalidArgument(
        fmt::format("--default-budget-ms = {}: expected > 0", config.default_budget.count()));
  }
  if (config.answer_margin.count() < 0) {
    throw InvalidArgument(
        fmt::format("--answer-margin-ms = {}: expected >= 0", config.answer_margin.count()));
  }
  if (config.shutdown_delay.count() < 0) {
    throw InvalidArgument(
        fmt::format("--shutdown-delay-ms = {}: expected >= 0", config.shutdown_delay.count()));
  }
  if (config.cancel_poll.count() <= 0) {
    throw InvalidArgument(
        fmt::format("--cancel-poll-ms = {}: expected > 0", config.cancel_poll.count()));
  }
}

int RunServer(const ServerConfig& config) {
  ValidateConfig(config);
  // Block the stop signals before gRPC starts its threads, so that every
  // thread inherits the mask and only sigwait below receives them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  // stdout carries the `listening on` line only; logs go to stderr.
  auto log = spdlog::stderr_logger_mt("gkplan-server");
  log->set_pattern("%Y-%m-%dT%H:%M:%S.%fZ %l %v", spdlog::pattern_time_type::utc);

  const auto credentials = MakeCredentials(config);
  PlannerService service(config, log);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config.listen, credentials, &port);
  builder.SetMaxReceiveMessageSize(static_cast<int>(config.limits.max_message_bytes));
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    log->error("cannot listen on {}", config.listen);
    return 1;
  }
  server->GetHealthCheckService()->SetServingStatus(v1::Planner::service_full_name(), true);
  std::unique_ptr<HealthPort> health;
  if (!config.health_listen.empty()) {
    health = HealthPort::Start(config.health_listen);
    if (!health) {
      log->error("cannot listen on --health-listen {}", config.health_listen);
      return 1;
    }
  }
  std::printf("listening on %s:%d\n", HostOf(config.listen).c_str(), port);
  if (health) std::printf("health on %s:%d\n", HostOf(config.health_listen).c_str(), health->port());
  std::fflush(stdout);
  log->info("listening on {}:{} workers={} max_queue={} tls={} mtls={} tokens={} health={}",
            HostOf(config.listen), port, service.workers(), config.max_queue,
            !config.tls_cert.empty(), !config.client_ca.empty(), !config.tokens_file.empty(),
            health ? fmt::format("{}:{}", HostOf(config.health_listen), health->port()) : "-");

  int signal = 0;
  sigwait(&stop_signals, &signal);
  server->GetHealthCheckService()->Shutdown();
  if (health) health->SetNotServing();
  if (config.shutdown_delay.count() > 0) {
    log->info("signal {}: health NOT_SERVING; still accepting calls for {} ms", signal,
              config.shutdown_delay.count());
    std::this_thread::sleep_for(config.shutdown_delay);
  }
  log->info("signal {}: refusing new calls, draining in-flight requests (up to {} ms)", signal,
            config.drain_timeout.count());
  server->Shutdown(std::chrono::system_clock::now() + config.drain_timeout);
  server->Wait();
  // The health port goes last: until the process exits, probes see NOT_SERVING.
  if (health) health->Shutdown();
  log->info("stopped");
  return 0;
}

}  // namespace gkplan::server
