// SPDX-License-Identifier: Apache-2.0
#include "tests/e2e/process.h"

#include "robot_bridge/dds/participant.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace gkplan::e2e {

Process::Process(const std::vector<std::string>& argv, std::string out_file, std::string err_file)
    : out_file_(std::move(out_file)), err_file_(std::move(err_file)) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    const int out = ::open(out_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out >= 0) ::dup2(out, 1);
    if (err >= 0) ::dup2(err, 2);
    ::execv(args[0], args.data());
    std::fprintf(stderr, "exec %s: %s\n", args[0], std::strerror(errno));
    ::_exit(127);
  }
}

Process::~Process() { Kill(); }

std::optional<int> Process::Wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!code_) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return code_;
}

void Process::Signal(int sig) {
  if (!code_) ::kill(pid_, sig);
}

void Process::Kill() {
  if (pid_ <= 0 || code_) return;
  ::kill(pid_, SIGKILL);
  Wait(std::chrono::milliseconds(10000));
}

std::optional<std::string> Process::StdoutLine(const std::string& prefix, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    std::istringstream lines(out());
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind(prefix, 0) == 0) return line.substr(prefix.size());
    }
    if (Wait(std::chrono::milliseconds(0))) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return std::nullopt;
}

std::string Process::out() const { return ReadText(out_file_); }
std::string Process::err() const { return ReadText(err_file_); }

RunResult RunToEnd(const std::vector<std::string>& argv, const std::string& dir, std::chrono::milliseconds timeout) {
  static std::atomic<int> counter{0};
  const std::string stem = dir + "/run" + std::to_string(counter++);
  Process p(argv, stem + ".out", stem + ".err");
  RunResult run;
  auto code = p.Wait(timeout);
  if (!code) {
    p.Kill();
    code = 137;
  }
  run.code = *code;
  run.out = p.out();
  run.err = p.err();
  return run;
}

ScratchDir::ScratchDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "gkplan-e2e-XXXXXX").string();
  if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

ScratchDir::~ScratchDir() {
  if (std::getenv("GKPLAN_E2E_KEEP") != nullptr) return;
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

std::uint32_t FreshDomain() {
  // 100..232: away from 0 and the low ids people use by hand; reserved, so
  // tests that ctest runs side by side never share a domain.
  return dds::ReserveDomainId(100);
}

}  // namespace gkplan::e2e
