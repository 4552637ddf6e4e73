// SPDX-License-Identifier: Apache-2.0
// Runs a program (the real gkplan binary in the CLI tests) as a child process
// and collects how it exited and what it printed.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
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

}  // namespace gkplan::testing
