// SPDX-License-Identifier: Apache-2.0
// Runs the real gkplan-server as a child process on a free loopback port.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace gkplan::testing {

/// A scratch directory removed with everything in it at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  /// path()/name
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// Writes `text` to `path`; aborts the test binary when it cannot.
void WriteFile(const std::string& path, const std::string& text);
std::string ReadFile(const std::string& path);

/// `gkplan-server --listen LISTEN ARGS…` with its stderr (the request log) in
/// a file. The constructor returns once the server printed `listening on
/// 127.0.0.1:PORT` (and, when ARGS hold --health-listen, `health on
/// 127.0.0.1:PORT`).
class ServerProcess {
 public:
  /// @param listen the --listen address; the default picks a free port.
  /// @throws std::runtime_error when the server exits or prints nothing
  ///   within 60 s; the message holds its stderr.
  explicit ServerProcess(const std::vector<std::string>& args = {}, const std::string& listen = "127.0.0.1:0");
  /// Kills the server (SIGKILL) when it still runs.
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  /// "127.0.0.1:PORT"
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }
  /// The --health-listen port, 0 without one.
  int health_port() const { return health_port_; }
  /// The server's process id (e.g. for its /proc/PID/status), -1 once it is reaped.
  pid_t pid() const { return pid_; }
  /// The server's stderr so far.
  std::string log() const { return ReadFile(log_file_); }
  /// Sends SIGTERM and waits (up to 60 s, then SIGKILL) for the exit.
  /// @returns the exit code, or 128 + signal when killed by one.
  int Stop();
  /// Sends SIGTERM and returns at once.
  void SendSigterm();
  /// Waits as Stop does, without sending anything first. @returns as Stop.
  int Wait();
  /// SIGKILL, as a crash, and reap.
  void Kill();
  /// Whether the process has not exited yet (reaps it when it has).
  bool Running();

 private:
  TempDir dir_;
  std::string log_file_;
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  int port_ = 0;
  int health_port_ = 0;
};

/// Runs `argv` to completion with stdout and stderr captured.
struct ProcessResult {
  int exit_code = -1;
  std::string output;  ///< stdout then stderr
};
ProcessResult RunProcess(const std::vector<std::string>& argv);

/// Starts `gkplan-server ARGS…` expecting it to refuse to start.
ProcessResult RunServerExpectingExit(const std::vector<std::string>& args);

/// A loopback port nothing listens on (bound, then released).
int UnusedPort();

/// How many times slower than a release build this build's processes run:
/// GKPLAN_TEST_TIME_SCALE from the environment (the sanitizer test presets
/// set it; an instrumented server answers 3-10 times slower), else 1.
/// Tests multiply the deadlines they mean as "short but enough" by it; a
/// value that is not a finite number >= 1 is a configuration error: it
/// throws std::runtime_error naming it (the test fails, its servers stop).
double TimeScale();

/// `base` times TimeScale(), rounded to whole milliseconds.
std::chrono::milliseconds Scaled(std::chrono::milliseconds base);

}  // namespace gkplan::testing
