// SPDX-License-Identifier: Apache-2.0
#include "tests/deploy/cluster.h"

#include <fcntl.h>
#include <grpcpp/grpcpp.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <sstream>
#include <stdexcept>

#include "grpc/health/v1/health.grpc.pb.h"
#include "proto/convert/convert.h"
#include "proto/convert/policy_check.h"

extern char** environ;

namespace gkplan::testing {
namespace {

using Clock = std::chrono::steady_clock;

/// How long a process may take to start or stop on a loaded 2-core machine [s].
constexpr int kProcessTimeoutS = 60;

pid_t Spawn(std::vector<std::string> argv, int stdout_fd, const std::string& stderr_file) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  if (stdout_fd >= 0) posix_spawn_file_actions_adddup2(&actions, stdout_fd, STDOUT_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_file.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> args;
  for (auto& arg : argv) args.push_back(arg.data());
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("posix_spawn " + argv[0] + ": " + std::strerror(rc));
  return pid;
}

int ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

/// waitpid with a timeout, then SIGKILL. @returns ExitCode.
int WaitFor(pid_t pid, std::chrono::seconds timeout) {
  const auto until = Clock::now() + timeout;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) != pid) {
    if (Clock::now() > until) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return ExitCode(status);
}

bool Accepts(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  close(fd);
  return ok;
}

}  // namespace

Replica::Replica(std::vector<std::string> args) : args_{"--health-listen", "127.0.0.1:0"} {
  args_.insert(args_.end(), args.begin(), args.end());
  process_ = std::make_unique<ServerProcess>(args_);
}

int Replica::ServedPlans() const {
  std::istringstream lines(log());
  int served = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.find(" rpc=Plan ") != std::string::npos &&
        line.find(" status=OK ") != std::string::npos) {
      ++served;
    }
  }
  return served;
}

void Replica::Restart() {
  if (process_->Running()) throw std::runtime_error("Replica::Restart: still running");
  const std::string listen = address();
  process_.reset();
  process_ = std::make_unique<ServerProcess>(args_, listen);
}

Nginx::Nginx(const std::vector<std::string>& servers) {
  // nginx cannot pick a free port itself: take one that was free a moment
  // ago, and try another if something took it in between.
  std::string failure;
  for (int attempt = 0; attempt < 5; ++attempt) {
    port_ = UnusedPort();
    std::vector<std::string> render = {"/bin/bash", GKPLAN_RENDER_NGINX, dir_.path(), address()};
    render.insert(render.end(), servers.begin(), servers.end());
    const ProcessResult rendered = RunProcess(render);
    if (rendered.exit_code != 0) {
      throw std::runtime_error("render-local.sh failed: " + rendered.output);
    }
    pid_ = Spawn({GKPLAN_NGINX_BIN, "-p", dir_.path(), "-c", dir_.File("nginx.conf"), "-g",
                  "daemon off;"},
                 -1, dir_.File("stderr.log"));
    const auto until = Clock::now() + std::chrono::seconds(kProcessTimeoutS);
    while (Clock::now() < until) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      if (Accepts(port_)) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
    failure = ReadFile(dir_.File("stderr.log")) + error_log();
  }
  throw std::runtime_error("nginx did not start: " + failure);
}

Nginx::~Nginx() {
  if (pid_ <= 0) return;
  kill(pid_, SIGQUIT);
  WaitFor(pid_, std::chrono::seconds(kProcessTimeoutS));
}

std::string HealthOf(const std::string& address, const std::string& service) {
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = health->Check(&context, request, &response);
  if (!status.ok()) return convert::StatusCodeName(status.error_code());
  return grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status());
}

bool WaitUntilServing(const std::string& address, std::chrono::seconds limit) {
  const auto until = Clock::now() + limit;
  while (Clock::now() < until) {
    if (HealthOf(address) == "SERVING") return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

PlanLoad::PlanLoad(client::ClientOptions options, const v1::PlanRequest& request, int total,
                   int clients)
    : client_(std::move(options)), request_(request) {
  for (int i = 0; i < clients; ++i) {
    threads_.emplace_back([this, total] {
      while (next_.fetch_add(1) < total) {
        v1::PlanResponse response;
        const grpc::Status status = client_.Plan(request_, &response);
        std::string code;
        std::string message;
        if (!status.ok()) {
          code = convert::StatusCodeName(status.error_code());
          message = status.error_message();
        } else if (std::string why = convert::CheckPolicy(request_.problem(), response);
                   !why.empty()) {
          code = "INVALID_POLICY";
          message = why;
        }
        if (code.empty()) {
          ++ok_;
        } else {
          std::lock_guard lock(mu_);
          auto& [count, first] = failures_[code];
          if (count++ == 0) first = message;
        }
        ++finished_;
      }
    });
  }
}

PlanLoad::~PlanLoad() { Join(); }

bool PlanLoad::WaitFinished(int n) const {
  const auto until = Clock::now() + std::chrono::seconds(kProcessTimeoutS);
  while (finished_.load() < n) {
    if (Clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

void PlanLoad::Join() {
  for (auto& thread : threads_) {
    if (thread.joinable()) thread.join();
  }
}

std::map<std::string, std::pair<int, std::string>> PlanLoad::failures() const {
  std::lock_guard lock(mu_);
  return failures_;
}

}  // namespace gkplan::testing
