// SPDX-License-Identifier: Apache-2.0
// Runs a program (the real gkplan binary in the CLI tests) as a child process
// and collects how it exited and what it printed.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace gkplan::testing {

struct ProcessResult {
  bool exited = false;  ///< a normal exit, not a signal
  int code = -1;        ///< exit code when `exited`, -1 otherwise
  int signal = 0;       ///< terminating signal otherwise
  std::string out;
  std::string err;
};

/// The whole of the file at `path`, empty when it cannot be read.
inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Replaces the file at `path` with `text`.
inline void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

struct RunOptions {
  /// The file the child reads as stdin.
  std::string stdin_file = "/dev/null";
  /// The child's whole environment as "NAME=value" entries; unset: this
  /// process's environment.
  std::optional<std::vector<std::string>> environment;
};

/// Runs `program args...` and waits for it. Its stdout and stderr go to
/// `scratch_dir`/stdout.txt and `scratch_dir`/stderr.txt (overwritten) and
/// are read back into the result. A failure to spawn or wait is a test
/// failure (ADD_FAILURE) and returns a result with `exited` false.
inline ProcessResult RunProcess(const std::string& program, const std::vector<std::string>& args,
                                const std::string& scratch_dir, const RunOptions& options = {}) {
  const std::string out = scratch_dir + "/stdout.txt";
  const std::string err = scratch_dir + "/stderr.txt";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, options.stdin_file.c_str(), O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> argv_storage{program};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& arg : argv_storage) argv.push_back(arg.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_storage = options.environment.value_or(std::vector<std::string>{});
  std::vector<char*> envp;
  for (std::string& entry : env_storage) envp.push_back(entry.data());
  envp.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(),
                                  options.environment ? envp.data() : environ);
  posix_spawn_file_actions_destroy(&actions);
  ProcessResult run;
  if (spawned != 0) {
    ADD_FAILURE() << "posix_spawn " << program << ": " << std::strerror(spawned);
    return run;
  }
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) {
    ADD_FAILURE() << "waitpid failed";
    return run;
  }
  run.exited = WIFEXITED(status);
  if (run.exited) run.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) run.signal = WTERMSIG(status);
  run.out = ReadFile(out);
  run.err = ReadFile(err);
  return run;
}

/// `program args...` running in the background, its stdout and stderr in
/// `scratch_dir`/stdout.txt and stderr.txt (as RunProcess). Killed (SIGKILL,
/// this one process) and reaped if it is still running when destroyed.
class BackgroundProcess {
 public:
  BackgroundProcess(const std::string& program, std::vector<std::string> args, const std::string& scratch_dir)
      : dir_(scratch_dir) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, (dir_ + "/stdout.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, (dir_ + "/stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    args.insert(args.begin(), program);
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    const int spawned = posix_spawn(&pid_, program.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) {
      ADD_FAILURE() << "posix_spawn " << program << ": " << std::strerror(spawned);
      pid_ = 0;
    }
  }
  BackgroundProcess(const BackgroundProcess&) = delete;
  BackgroundProcess& operator=(const BackgroundProcess&) = delete;
  ~BackgroundProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

  /// Still running (not yet reaped)?
  bool Running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) != pid_) return true;
    Reap(status);
    return false;
  }
  /// Whether it has exited (and been reaped into Wait()'s result).
  bool Exited() { return !Running(); }
  /// Waits for it to exit.
  ProcessResult Wait() {
    if (pid_ > 0) {
      int status = 0;
      if (waitpid(pid_, &status, 0) == pid_) Reap(status);
    }
    return result_;
  }
  /// Sends `signal` and waits up to `patience` for the exit, then SIGKILLs
  /// it; `*seconds` [s] is how long the exit took.
  ProcessResult Stop(int signal, std::chrono::nanoseconds patience, double* seconds = nullptr) {
    const auto start = std::chrono::steady_clock::now();
    if (pid_ > 0) {
      kill(pid_, signal);
      int status = 0;
      while (waitpid(pid_, &status, WNOHANG) == 0) {
        if (std::chrono::steady_clock::now() - start > patience) {
          kill(pid_, SIGKILL);
          waitpid(pid_, &status, 0);
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      Reap(status);
    }
    if (seconds) *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result_;
  }
  /// What it has written to stderr so far.
  std::string err() const { return ReadFile(dir_ + "/stderr.txt"); }

 private:
  void Reap(int status) {
    pid_ = 0;
    result_.exited = WIFEXITED(status);
    if (result_.exited) result_.code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) result_.signal = WTERMSIG(status);
    result_.out = ReadFile(dir_ + "/stdout.txt");
    result_.err = ReadFile(dir_ + "/stderr.txt");
  }
  std::string dir_;
  pid_t pid_ = 0;
  ProcessResult result_;
};

}  // namespace gkplan::testing
