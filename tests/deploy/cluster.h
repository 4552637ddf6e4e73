// SPDX-License-Identifier: Apache-2.0
// Scale-out on loopback for the deploy tests: real gkplan-server replicas,
// real nginx in front of them (deploy/nginx/local.conf.in rendered by
// deploy/nginx/render-local.sh), health checks and a closed-loop load of Plan
// requests from many client threads.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "client/remote.h"
#include "tests/integration/server_process.h"

namespace gkplan::testing {

/// `gkplan-server --listen 127.0.0.1:PORT --health-listen 127.0.0.1:0 ARGS…`
/// (a ServerProcess), its request log in a file. Killed (SIGKILL) when
/// destroyed while running.
class Replica {
 public:
  /// Starts on a free port. @throws std::runtime_error when it does not start
  ///   within 60 s (the message holds its log).
  explicit Replica(std::vector<std::string> args = {});
  Replica(const Replica&) = delete;
  Replica& operator=(const Replica&) = delete;

  std::string address() const { return process_->address(); }
  std::string health_address() const { return "127.0.0.1:" + std::to_string(process_->health_port()); }
  /// The request log of the running (or last) process.
  std::string log() const { return process_->log(); }
  /// Plan calls this process answered OK, from its request log.
  int ServedPlans() const;

  /// SIGKILL, as a crash: in-flight calls die with it.
  void Kill() { process_->Kill(); }
  /// Sends SIGTERM and returns at once.
  void SendSigterm() { process_->SendSigterm(); }
  bool Running() { return process_->Running(); }
  /// Waits up to 60 s for the exit (then SIGKILL). @returns the exit code,
  /// or 128 + signal.
  int Wait() { return process_->Wait(); }
  /// Starts a new process on the same port (after Kill or Wait).
  /// @throws std::runtime_error as the constructor.
  void Restart();

 private:
  std::vector<std::string> args_;  ///< --health-listen 127.0.0.1:0 ARGS…
  std::unique_ptr<ServerProcess> process_;
};

/// nginx in the foreground, unprivileged, on a free loopback port, balancing
/// over `servers`; everything it writes is in its own scratch directory.
class Nginx {
 public:
  /// @throws std::runtime_error when nginx does not start (message: its log).
  explicit Nginx(const std::vector<std::string>& servers);
  /// Stops nginx (SIGQUIT: finish the calls in flight) and reaps it.
  ~Nginx();
  Nginx(const Nginx&) = delete;
  Nginx& operator=(const Nginx&) = delete;
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string error_log() const { return ReadFile(dir_.File("error.log")); }

 private:
  TempDir dir_;
  pid_t pid_ = -1;
  int port_ = 0;
};

/// grpc.health.v1.Health/Check of `service` at `address` (plaintext):
/// "SERVING", "NOT_SERVING", or the error code's name (e.g. "UNAVAILABLE").
std::string HealthOf(const std::string& address, const std::string& service = "");

/// Waits until HealthOf(address) is "SERVING", up to `limit`.
bool WaitUntilServing(const std::string& address, std::chrono::seconds limit);

/// `clients` threads share one PlannerClient and send `total` Plan requests
/// between them, each answer checked with convert::CheckPolicy.
class PlanLoad {
 public:
  PlanLoad(client::ClientOptions options, const v1::PlanRequest& request, int total, int clients);
  ~PlanLoad();
  PlanLoad(const PlanLoad&) = delete;
  PlanLoad& operator=(const PlanLoad&) = delete;

  /// Requests finished so far (answered or failed).
  int finished() const { return finished_.load(); }
  /// Waits until `finished() >= n`, up to 60 s. @returns whether it got there.
  bool WaitFinished(int n) const;
  /// Waits for every client thread.
  void Join();

  int ok() const { return ok_.load(); }
  /// Failures by status code name ("INVALID_POLICY" for an OK answer whose
  /// policy fails CheckPolicy), with the first message of each.
  std::map<std::string, std::pair<int, std::string>> failures() const;

 private:
  client::PlannerClient client_;
  const v1::PlanRequest request_;
  std::atomic<int> next_{0};
  std::atomic<int> finished_{0};
  std::atomic<int> ok_{0};
  mutable std::mutex mu_;
  std::map<std::string, std::pair<int, std::string>> failures_;
  std::vector<std::thread> threads_;
};

}  // namespace gkplan::testing
