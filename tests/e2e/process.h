// SPDX-License-Identifier: Apache-2.0
// A child process of an e2e test: the real gkplan binaries, with stdout and
// stderr in files, stopped (SIGKILL) when the object goes.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace gkplan::e2e {

class Process {
 public:
  /// Starts argv[0] with the arguments; stdout to `out_file`, stderr to `err_file`.
  Process(const std::vector<std::string>& argv, std::string out_file, std::string err_file);
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  /// The exit code (128 + signal) once it exited within `timeout`, else nullopt.
  std::optional<int> Wait(std::chrono::milliseconds timeout);
  void Signal(int sig);
  /// SIGKILL and reap.
  void Kill();
  /// The first stdout line starting with `prefix`, without it, waiting up to `timeout`.
  std::optional<std::string> StdoutLine(const std::string& prefix, std::chrono::milliseconds timeout);
  std::string out() const;
  std::string err() const;
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  std::string out_file_;
  std::string err_file_;
  std::optional<int> code_;
};

/// Runs argv to completion (at most `timeout`, then SIGKILL: code 137).
struct RunResult {
  int code = -1;
  std::string out;
  std::string err;
};
RunResult RunToEnd(const std::vector<std::string>& argv, const std::string& dir, std::chrono::milliseconds timeout);

/// A directory removed at destruction (kept when GKPLAN_E2E_KEEP is set).
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string ReadText(const std::string& path);
void WriteText(const std::string& path, const std::string& text);

/// A DDS domain for one test stack: distinct per process and per call.
std::uint32_t FreshDomain();

}  // namespace gkplan::e2e
