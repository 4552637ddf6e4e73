// SPDX-License-Identifier: Apache-2.0
#include "client/cli.h"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <vector>

#include "core/util/format.h"

#ifndef GKPLAN_SOURCE_DIR
#define GKPLAN_SOURCE_DIR ""
#endif

namespace gkplan::client {
namespace {

/// The flag SIGINT sets; lock-free, so a signal handler may store to it.
std::atomic<bool>* g_cancel = nullptr;
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void OnSigint(int /*signal*/) {
  if (g_cancel != nullptr) g_cancel->store(true);
  // A second Ctrl-C ends the process the ordinary way.
  std::signal(SIGINT, SIG_DFL);
}

/// `message` on one line: newlines become spaces.
std::string OneLine(std::string message) {
  for (char& c : message) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return message;
}

std::string DisplayName(const std::string& file) { return file == "-" ? "<stdin>" : file; }

}  // namespace

std::string FindRepoFile(const std::string& relative) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self_dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  std::vector<fs::path> roots;
  if (!ec) roots = {self_dir / ".." / "..", self_dir / ".."};
  roots.push_back(fs::path(GKPLAN_SOURCE_DIR));
  roots.push_back(fs::current_path());
  for (const fs::path& root : roots) {
    if (root.empty()) continue;
    const fs::path p = fs::weakly_canonical(root / relative, ec);
    if (!ec && fs::exists(p)) return p.string();
  }
  return {};
}

void AddBackendOptions(CLI::App* command, CliContext& ctx) {
  command->add_option("--server", ctx.backend.servers,
                      "gkplan-server address host:port (repeatable); none = plan in-process");
  command->add_flag("--round-robin", ctx.backend.round_robin,
                    "send requests to the --server addresses in turn (replicas), not to the first "
                    "that answers");
  command->add_option("--timeout", ctx.backend.timeout_s, "Per-request deadline [s]; 0 = none")
      ->check(CLI::NonNegativeNumber);
  command->add_option("--tls-ca", ctx.backend.tls_ca, "PEM file of the server's CA (enables TLS)");
  command->add_option("--tls-cert", ctx.backend.tls_cert, "PEM client certificate (mutual TLS)");
  command->add_option("--tls-key", ctx.backend.tls_key, "PEM client key (mutual TLS)");
  command->add_option("--token-file", ctx.backend.token_file, "File holding a bearer token");
}

std::string ReadInput(const std::string& file) {
  if (file == "-") {
    std::string text{std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>()};
    if (std::cin.bad()) throw CliError(kExitBadInput, "<stdin>: cannot read");
    return text;
  }
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    throw CliError(kExitBadInput, Format("{}: cannot read (is a directory)", file));
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw CliError(kExitBadInput, Format("{}: cannot read ({})", file, std::strerror(errno)));
  }
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw CliError(kExitBadInput, Format("{}: cannot read (I/O error)", file));
  return text;
}

void WriteOutput(const std::string& file, const std::string& text) {
  if (file.empty() || file == "-") {
    std::cout << text;
    if (!text.empty() && text.back() != '\n') std::cout << '\n';
    std::cout.flush();
    if (!std::cout) throw CliError(kExitBadInput, "<stdout>: cannot write");
    return;
  }
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw CliError(kExitBadInput, Format("{}: cannot write ({})", file, std::strerror(errno)));
  }
  out << text;
  if (!text.empty() && text.back() != '\n') out << '\n';
  out.close();
  if (!out) throw CliError(kExitBadInput, Format("{}: cannot write (I/O error)", file));
}

void ReadMessage(const std::string& file, google::protobuf::Message* msg) {
  const std::string text = ReadInput(file);
  try {
    convert::ParseJson(text, msg, DisplayName(file));
  } catch (const InvalidArgument& e) {
    throw CliError(kExitBadInput, e.what());
  }
}

void CheckStatus(const grpc::Status& status, const std::string& file) {
  if (status.ok()) return;
  if (status.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
    throw CliError(kExitBadInput, Format("{}: {}", DisplayName(file), status.error_message()));
  }
  throw CliError(kExitBackendError,
                 Format("{}: {}", StatusCodeName(status.error_code()), status.error_message()));
}

int RunCli(CLI::App& app, CliContext& ctx, int argc, char** argv) {
  app.require_subcommand(1);
  ctx.backend.cancel = &ctx.cancel;
  g_cancel = &ctx.cancel;
  std::signal(SIGINT, OnSigint);
  // A closed stdout (`gkplan plan ... | head`) is a write error, not a death by signal.
  std::signal(SIGPIPE, SIG_IGN);
  try {
    app.parse(argc, argv);
    return 0;
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  } catch (const CliError& e) {
    std::cerr << OneLine(e.what()) << '\n';
    return e.exit_code();
  } catch (const InvalidArgument& e) {
    std::cerr << OneLine(e.what()) << '\n';
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "INTERNAL: " << OneLine(e.what()) << '\n';
    return kExitBackendError;
  }
}

}  // namespace gkplan::client
