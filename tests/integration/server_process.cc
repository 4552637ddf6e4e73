// SPDX-License-Identifier: Apache-2.0
#include "tests/integration/server_process.h"

#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace gkplan::testing {
namespace {

/// How long a server may take to start or stop on a loaded machine [s].
constexpr int kProcessTimeoutS = 60;

std::vector<char*> Argv(std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  return argv;
}

int ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

/// waitpid with a timeout; SIGKILL when it runs out.
int WaitFor(pid_t pid, std::chrono::seconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) return ExitCode(status);
    if (std::chrono::steady_clock::now() > until) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return ExitCode(status);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

/// One line of `fd` without its newline, read up to `until`; nullopt when
/// the writer is gone or time is up.
std::optional<std::string> ReadLine(int fd, std::chrono::steady_clock::time_point until) {
  std::string line;
  while (line.empty() || line.back() != '\n') {
    pollfd poll_fd{fd, POLLIN, 0};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
    char c = 0;
    if (left.count() <= 0 || poll(&poll_fd, 1, static_cast<int>(left.count())) <= 0 || read(fd, &c, 1) != 1) {
      return std::nullopt;
    }
    line.push_back(c);
  }
  line.pop_back();
  return line;
}

}  // namespace

TempDir::TempDir() {
  std::string pattern =
      (std::filesystem::temp_directory_path() / "gkplan-integration-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("mkdtemp: " + std::string(std::strerror(errno)));
  }
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error(path + ": cannot write");
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

ServerProcess::ServerProcess(const std::vector<std::string>& args, const std::string& listen)
    : log_file_(dir_.File("server.log")) {
  std::vector<std::string> command = {GKPLAN_SERVER_BIN, "--listen", listen};
  command.insert(command.end(), args.begin(), args.end());
  int out[2];
  if (pipe(out) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, out[0]);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_file_.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  auto argv = Argv(command);
  const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  stdout_fd_ = out[0];
  if (rc != 0) throw std::runtime_error("posix_spawn " + command[0] + ": " + std::strerror(rc));

  // The first stdout line names the port, the second the health port.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(kProcessTimeoutS);
  auto port_after = [&](const std::string& prefix) {
    const std::optional<std::string> line = ReadLine(stdout_fd_, until);
    if (!line) {
      const int code = WaitFor(pid_, std::chrono::seconds(1));
      pid_ = -1;
      throw std::runtime_error("gkplan-server did not start (exit " + std::to_string(code) +
                               "): " + log());
    }
    if (line->rfind(prefix, 0) != 0) {
      throw std::runtime_error("unexpected line of gkplan-server: " + *line + " (expected " + prefix + "PORT)");
    }
    return std::stoi(line->substr(prefix.size()));
  };
  port_ = port_after("listening on 127.0.0.1:");
  if (std::find(args.begin(), args.end(), "--health-listen") != args.end()) {
    health_port_ = port_after("health on 127.0.0.1:");
  }
}

ServerProcess::~ServerProcess() {
  Kill();
  if (stdout_fd_ >= 0) close(stdout_fd_);
}

int ServerProcess::Stop() {
  SendSigterm();
  return Wait();
}

void ServerProcess::SendSigterm() {
  if (pid_ > 0) kill(pid_, SIGTERM);
}

int ServerProcess::Wait() {
  if (pid_ <= 0) return -1;
  const int code = WaitFor(pid_, std::chrono::seconds(kProcessTimeoutS));
  pid_ = -1;
  // A server that did not end with 0 (a sanitizer's report ends it with 66
  // or 23, which the log holds) shows its log, whatever the test asserts next.
  if (code != 0) std::fprintf(stderr, "gkplan-server ended with %d; its log:\n%s\n", code, log().c_str());
  return code;
}

void ServerProcess::Kill() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
}

bool ServerProcess::Running() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) != pid_) return true;
  pid_ = -1;
  return false;
}

ProcessResult RunProcess(const std::vector<std::string>& args) {
  TempDir dir;
  const std::string output = dir.File("output");
  std::vector<std::string> command = args;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, output.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  auto argv = Argv(command);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ProcessResult result;
  if (rc != 0) {
    result.output = "posix_spawn " + command[0] + ": " + std::strerror(rc);
    return result;
  }
  result.exit_code = WaitFor(pid, std::chrono::seconds(150));
  result.output = ReadFile(output);
  return result;
}

ProcessResult RunServerExpectingExit(const std::vector<std::string>& args) {
  std::vector<std::string> command = {GKPLAN_SERVER_BIN, "--listen", "127.0.0.1:0"};
  command.insert(command.end(), args.begin(), args.end());
  return RunProcess(command);
}

int UnusedPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

double TimeScale() {
  static const double scale = [] {
    const char* env = std::getenv("GKPLAN_TEST_TIME_SCALE");
    if (env == nullptr || *env == '\0') return 1.0;
    char* end = nullptr;
    const double value = std::strtod(env, &end);
    if (end == env || *end != '\0' || !std::isfinite(value) || value < 1.0) {
      throw std::runtime_error(std::string("GKPLAN_TEST_TIME_SCALE: \"") + env + "\": expected a number >= 1");
    }
    return value;
  }();
  return scale;
}

std::chrono::milliseconds Scaled(std::chrono::milliseconds base) {
  return std::chrono::milliseconds(std::llround(static_cast<double>(base.count()) * TimeScale()));
}

}  // namespace gkplan::testing
