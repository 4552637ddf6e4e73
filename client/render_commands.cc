// SPDX-License-Identifier: Apache-2.0
// `gkplan render FILE`: a PlanResponse JSON as an SVG picture of the policy
// graph, optionally rasterised to PNG by rsvg-convert (librsvg2-bin).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/cli.h"
#include "client/render.h"
#include "core/util/format.h"

extern char** environ;

namespace gkplan::client {
namespace {

constexpr char kRasteriser[] = "rsvg-convert";

struct RenderArgs {
  std::string response;
  std::string request;
  std::string out;
  std::string png;
  int depth = RenderOptions{}.max_depth;
};

/// The first executable `name` in a directory of $PATH.
std::optional<std::string> FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return std::nullopt;
  std::string dirs = path;
  std::size_t begin = 0;
  while (begin <= dirs.size()) {
    std::size_t end = dirs.find(':', begin);
    if (end == std::string::npos) end = dirs.size();
    const std::string dir = end > begin ? dirs.substr(begin, end - begin) : ".";
    const std::string candidate = dir + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0 && !std::filesystem::is_directory(candidate)) {
      return candidate;
    }
    begin = end + 1;
  }
  return std::nullopt;
}

/// A file in the temporary directory, removed when this goes out of scope.
class TempFile {
 public:
  explicit TempFile(const std::string& suffix) {
    std::string templ =
        (std::filesystem::temp_directory_path() / "gkplan_render_XXXXXX").string() + suffix;
    const int fd = ::mkstemps(templ.data(), static_cast<int>(suffix.size()));
    if (fd < 0) {
      throw CliError(kExitBackendError, Format("{}: cannot create a temporary file ({})", templ,
                                               std::strerror(errno)));
    }
    ::close(fd);
    path_ = templ;
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// The first line of `path`, or "" when it is empty or unreadable.
std::string FirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

/// Runs `rsvg-convert -f png -o png svg`.
/// @throws CliError (exit 1) when rsvg-convert is not on PATH, cannot start,
///   or fails; the message carries its first line of stderr.
void Rasterise(const std::string& svg_file, const std::string& png_file) {
  const std::optional<std::string> tool = FindOnPath(kRasteriser);
  if (!tool) {
    throw CliError(kExitBackendError,
                   Format("--png {}: {} not found on PATH (install the Debian package "
                          "librsvg2-bin, or drop --png and convert the SVG yourself)",
                          png_file, kRasteriser));
  }
  const TempFile err(".txt");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err.path().c_str(), O_WRONLY | O_TRUNC, 0);
  std::vector<std::string> args{*tool, "-f", "png", "-o", png_file, svg_file};
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, tool->c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    throw CliError(kExitBackendError,
                   Format("--png: cannot run {} ({})", *tool, std::strerror(spawned)));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      throw CliError(kExitBackendError,
                     Format("--png: waiting for {}: {}", *tool, std::strerror(errno)));
    }
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string why = FirstLine(err.path());
    throw CliError(kExitBackendError,
                   Format("--png {}: {} failed ({}){}", png_file, kRasteriser,
                          WIFEXITED(status) ? Format("exit {}", WEXITSTATUS(status))
                                            : Format("signal {}", WTERMSIG(status)),
                          why.empty() ? std::string() : ": " + why));
  }
}

void Render(const RenderArgs& args) {
  v1::PlanResponse response;
  ReadMessage(args.response, &response);
  v1::PlanRequest request;
  if (!args.request.empty()) ReadMessage(args.request, &request);
  RenderOptions options;
  options.max_depth = args.depth;
  const std::string svg =
      RenderPolicySvg(response, args.request.empty() ? nullptr : &request, options);
  const bool svg_to_file = !args.out.empty() && args.out != "-";
  if (args.png.empty()) {
    WriteOutput(args.out, svg);
    return;
  }
  // Fails early, with exit 2, on an unwritable PNG path.
  WriteOutput(args.png, "");
  if (svg_to_file) {
    WriteOutput(args.out, svg);
    Rasterise(args.out, args.png);
    return;
  }
  const TempFile svg_file(".svg");
  WriteOutput(svg_file.path(), svg);
  Rasterise(svg_file.path(), args.png);
  if (args.out == "-") WriteOutput("", svg);
}

}  // namespace

void RegisterRenderCommands(CLI::App& app, CliContext& ctx) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* command =
      app.add_subcommand("render", "Draw a PlanResponse JSON as an SVG (or PNG) policy graph");
  command->add_option("file", args->response, "PlanResponse JSON file (- = stdin)")->required();
  command->add_option("--request", args->request,
                      "The PlanRequest JSON it answers (for candidate names and the goal vertex)");
  command->add_option("--out", args->out,
                      "Write the SVG here (default stdout; with --png only if given)");
  command->add_option("--depth", args->depth, "Deepest BFS layer drawn (node 0 is layer 0)")
      ->check(CLI::Range(0, 10000));
  command->add_option("--png", args->png, "Also rasterise to this PNG file with rsvg-convert");
  AddBackendOptions(command, ctx);
  command->callback([args] { Render(*args); });
}

}  // namespace gkplan::client
