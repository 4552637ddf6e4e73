// SPDX-License-Identifier: Apache-2.0
#include "client/remote.h"

#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>

#include <algorithm>
#include <condition_variable>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include "core/gkgraph/types.h"
#include "core/tsan_annotations.h"

namespace gkplan::client {
namespace {

using Clock = std::chrono::system_clock;

/// How often a running call checks the cancel flag [ms].
constexpr std::chrono::milliseconds kCancelPoll{10};

std::string ReadPem(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument(std::string(what) + " " + path + ": cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::shared_ptr<grpc::ChannelCredentials> MakeCredentials(const ClientOptions& options) {
  if (options.tls_cert.empty() != options.tls_key.empty()) {
    throw InvalidArgument("--tls-cert and --tls-key: give both or neither");
  }
  if (options.tls_ca.empty() && options.tls_cert.empty()) {
    return grpc::InsecureChannelCredentials();
  }
  grpc::SslCredentialsOptions ssl;
  if (!options.tls_ca.empty()) ssl.pem_root_certs = ReadPem(options.tls_ca, "--tls-ca");
  if (!options.tls_cert.empty()) {
    ssl.pem_cert_chain = ReadPem(options.tls_cert, "--tls-cert");
    ssl.pem_private_key = ReadPem(options.tls_key, "--tls-key");
  }
  return grpc::SslCredentials(ssl);
}

/// Waits for a callback-API call to complete, cancelling it when the user's
/// flag is set.
class Completion {
 public:
  /// Called before the call starts: gRPC runs the callback (Done) on its own
  /// thread after that, an order ThreadSanitizer cannot see inside Debian's
  /// uninstrumented gRPC, so it is stated here (core/tsan_annotations.h).
  void Starting() { tsan::Release(this); }

  void Done(grpc::Status status) {
    tsan::Acquire(this);
    std::lock_guard lock(mu_);
    status_ = std::move(status);
    done_ = true;
    cv_.notify_all();
  }

  /// `*cancelled`: whether this call was cancelled here, on the user's flag.
  grpc::Status Wait(grpc::ClientContext& context, const std::atomic<bool>* cancel, bool* cancelled) {
    std::unique_lock lock(mu_);
    *cancelled = false;
    if (cancel == nullptr) {
      cv_.wait(lock, [this] { return done_; });
    } else {
      while (!cv_.wait_for(lock, kCancelPoll, [this] { return done_; })) {
        if (!*cancelled && cancel->load()) {
          context.TryCancel();
          *cancelled = true;
        }
      }
    }
    return status_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false;
  grpc::Status status_;
};

/// Sleeps `duration`, returning early when the flag is set.
void SleepUnlessCancelled(std::chrono::milliseconds duration, const std::atomic<bool>* cancel) {
  const auto until = std::chrono::steady_clock::now() + duration;
  while (std::chrono::steady_clock::now() < until) {
    if (cancel != nullptr && cancel->load()) return;
    std::this_thread::sleep_for(std::min(kCancelPoll, duration));
  }
}

class RemoteBackend final : public PlannerBackend {
 public:
  explicit RemoteBackend(ClientOptions options) : client_(std::move(options)) {}

  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    return client_.Plan(request, response);
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request,
                            v1::UpdateBeliefResponse* response) override {
    return client_.UpdateBelief(request, response);
  }
  grpc::Status Simulate(const v1::SimulateRequest& request,
                        v1::SimulateResponse* response) override {
    return client_.Simulate(request, response);
  }

 private:
  PlannerClient client_;
};

}  // namespace

PlannerClient::PlannerClient(ClientOptions options) : options_(std::move(options)) {
  if (options_.servers.empty()) throw InvalidArgument("--server: at least one address needed");
  if (options_.max_attempts < 1) {
    throw InvalidArgument("max_attempts = " + std::to_string(options_.max_attempts) +
                          ": expected >= 1");
  }
  const auto credentials = MakeCredentials(options_);
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options_.max_response_bytes);
  // Retries are ours (with failover between servers), not the channel's.
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 0);
  // A server that was killed and restarted is used again within max_backoff.
  const int reconnect_ms = static_cast<int>(std::min<long long>(options_.max_backoff.count(), std::numeric_limits<int>::max()));
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, std::max(reconnect_ms, 100));
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, std::min(std::max(reconnect_ms, 100), 1000));
  if (options_.round_robin) args.SetLoadBalancingPolicyName("round_robin");
  if (!options_.tls_server_name.empty()) {
    args.SetSslTargetNameOverride(options_.tls_server_name);
  }
  for (const auto& server : options_.servers) {
    stubs_.push_back(v1::Planner::NewStub(grpc::CreateCustomChannel(server, credentials, args)));
  }
}

template <typename Request, typename Response, typename Start, typename Blocking>
grpc::Status PlannerClient::Invoke(const Request& request, Response* response, Start start,
                                   Blocking blocking) {
  const bool has_deadline = options_.timeout.count() > 0;
  const Clock::time_point deadline = Clock::now() + options_.timeout;
  const std::size_t n = stubs_.size();
  const std::size_t first = options_.round_robin ? next_.fetch_add(1, std::memory_order_relaxed) % n
                                                 : preferred_.load(std::memory_order_relaxed);
  grpc::Status status;
  std::chrono::milliseconds backoff = options_.initial_backoff;
  for (int attempt = 0; attempt < options_.max_attempts; ++attempt) {
    if (attempt > 0 && attempt % static_cast<int>(n) == 0) {
      // Every server failed once this round: back off before the next.
      auto wait = backoff;
      if (has_deadline) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
        if (left <= wait) break;
      }
      SleepUnlessCancelled(wait, options_.cancel);
      backoff = std::min(backoff * 2, options_.max_backoff);
    }
    if (options_.cancel != nullptr && options_.cancel->load()) {
      return {grpc::StatusCode::CANCELLED, "cancelled by the user"};
    }
    const std::size_t index = (first + static_cast<std::size_t>(attempt)) % n;
    grpc::ClientContext context;
    if (has_deadline) context.set_deadline(deadline);
    if (!options_.token.empty()) context.AddMetadata("authorization", "Bearer " + options_.token);
    response->Clear();
    bool cancelled_here = false;
    if (options_.cancel == nullptr && options_.blocking_calls) {
      // Nothing to watch while waiting: the blocking call, whose thread
      // receives the answer itself instead of being woken by gRPC's.
      status = blocking(*stubs_[index], &context, request, response);
    } else {
      Completion completion;
      completion.Starting();
      start(*stubs_[index], &context, &request, response,
            [&completion](grpc::Status s) { completion.Done(std::move(s)); });
      status = completion.Wait(context, options_.cancel, &cancelled_here);
    }
    // CANCELLED that this client did not ask for: the server dropped the call
    // unanswered (a call it had not yet started when it shut down), or a
    // proxy did; gkplan-server itself answers CANCELLED only to a client that
    // cancelled. Like UNAVAILABLE, safe to send again elsewhere.
    const bool dropped = status.error_code() == grpc::StatusCode::CANCELLED && !cancelled_here &&
                         !(options_.cancel != nullptr && options_.cancel->load());
    if (status.error_code() != grpc::StatusCode::UNAVAILABLE && !dropped) {
      preferred_.store(index, std::memory_order_relaxed);
      return status;
    }
  }
  return status;
}

grpc::Status PlannerClient::Plan(const v1::PlanRequest& request, v1::PlanResponse* response) {
  return Invoke(request, response,
                [](v1::Planner::Stub& stub, grpc::ClientContext* context,
                   const v1::PlanRequest* req, v1::PlanResponse* resp,
                   std::function<void(grpc::Status)> done) {
                  stub.async()->Plan(context, req, resp, std::move(done));
                },
                [](v1::Planner::Stub& stub, grpc::ClientContext* context, const v1::PlanRequest& req,
                   v1::PlanResponse* resp) { return stub.Plan(context, req, resp); });
}

grpc::Status PlannerClient::UpdateBelief(const v1::UpdateBeliefRequest& request,
                                         v1::UpdateBeliefResponse* response) {
  return Invoke(request, response,
                [](v1::Planner::Stub& stub, grpc::ClientContext* context,
                   const v1::UpdateBeliefRequest* req, v1::UpdateBeliefResponse* resp,
                   std::function<void(grpc::Status)> done) {
                  stub.async()->UpdateBelief(context, req, resp, std::move(done));
                },
                [](v1::Planner::Stub& stub, grpc::ClientContext* context, const v1::UpdateBeliefRequest& req,
                   v1::UpdateBeliefResponse* resp) { return stub.UpdateBelief(context, req, resp); });
}

grpc::Status PlannerClient::Simulate(const v1::SimulateRequest& request,
                                     v1::SimulateResponse* response) {
  return Invoke(request, response,
                [](v1::Planner::Stub& stub, grpc::ClientContext* context,
                   const v1::SimulateRequest* req, v1::SimulateResponse* resp,
                   std::function<void(grpc::Status)> done) {
                  stub.async()->Simulate(context, req, resp, std::move(done));
                },
                [](v1::Planner::Stub& stub, grpc::ClientContext* context, const v1::SimulateRequest& req,
                   v1::SimulateResponse* resp) { return stub.Simulate(context, req, resp); });
}

std::string ReadTokenFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InvalidArgument("--token-file " + path + ": cannot be read");
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    std::string last;
    for (std::string word; fields >> word;) {
      if (last.empty() && word.front() == '#') break;
      last = word;
    }
    if (!last.empty()) return last;
  }
  throw InvalidArgument("--token-file " + path + ": holds no token");
}

ClientOptions ClientOptionsFrom(const BackendOptions& options) {
  ClientOptions client;
  client.servers = options.servers;
  client.round_robin = options.round_robin;
  client.tls_ca = options.tls_ca;
  client.tls_cert = options.tls_cert;
  client.tls_key = options.tls_key;
  if (!options.token_file.empty()) client.token = ReadTokenFile(options.token_file);
  if (options.timeout_s > 0.0) {
    client.timeout = std::chrono::milliseconds(static_cast<long long>(options.timeout_s * 1000.0));
  }
  client.cancel = options.cancel;
  return client;
}

std::unique_ptr<PlannerBackend> MakeRemoteBackend(const BackendOptions& options) {
  return MakeRemoteBackend(ClientOptionsFrom(options));
}

std::unique_ptr<PlannerBackend> MakeRemoteBackend(ClientOptions options) {
  return std::make_unique<RemoteBackend>(std::move(options));
}

}  // namespace gkplan::client
