// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/dds/participant.h"

#include <fcntl.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

#include "core/gkgraph/types.h"
#include "robot_bridge/dds/internal.h"

namespace gkplan::dds {

static_assert(std::is_same_v<dds_entity_t, std::int32_t>, "topics.h stores handles as int32_t");

DdsError::DdsError(const std::string& call, std::int32_t retcode)
    : std::runtime_error(fmt::format("{}: {} ({})", call, dds_strretcode(retcode), retcode)),
      retcode_(retcode) {}

std::uint32_t DefaultDomainId() {
  const char* text = std::getenv("ROS_DOMAIN_ID");
  if (text == nullptr) return 0;
  std::uint32_t id = 0;
  const char* end = text + std::strlen(text);
  const auto [ptr, ec] = std::from_chars(text, end, id);
  if (ec != std::errc() || ptr != end || id > kMaxDomainId) return 0;
  return id;
}

std::uint32_t ReserveDomainId(std::uint32_t first) {
  if (first > kMaxDomainId) {
    throw std::runtime_error(fmt::format("ReserveDomainId: first {}: expected at most {}", first, kMaxDomainId));
  }
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  const std::uint32_t n = kMaxDomainId - first + 1;
  const std::uint32_t start = static_cast<std::uint32_t>(::getpid()) % n;
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t id = first + (start + k) % n;
    const std::string path = (dir / fmt::format("gkplan-dds-domain-{}.lock", id)).string();
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    // Held (on purpose never closed) until the process ends. A second call
    // in this process opens its own description, which the lock refuses.
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return id;
    ::close(fd);
  }
  throw std::runtime_error(fmt::format("ReserveDomainId: every domain id in [{}, {}] is held by another process", first,
                             kMaxDomainId));
}

namespace internal {

dds_return_t Check(dds_return_t rc, const std::string& call) {
  if (rc < 0) throw DdsError(call, rc);
  return rc;
}

spdlog::logger& Log() {
  static const std::shared_ptr<spdlog::logger> logger = [] {
    if (auto existing = spdlog::get("gkplan-dds")) return existing;
    return spdlog::stderr_logger_mt("gkplan-dds");
  }();
  return *logger;
}

namespace {

/// The domains this process has open: Cyclone allows one configuration per
/// domain id and process, so participants of one domain share it.
struct DomainRegistry {
  struct Entry {
    dds_entity_t handle = 0;
    std::string config;  ///< what the domain was created with, for messages
    int participants = 0;
  };
  std::mutex mutex;
  std::map<std::uint32_t, Entry> domains;
};

DomainRegistry& Registry() {
  static DomainRegistry registry;
  return registry;
}

/// The Cyclone configuration string for `config_file`, and how to name it.
struct ConfigSource {
  std::string cyclone;      ///< passed to dds_create_domain
  std::string description;  ///< for messages
};

ConfigSource ResolveConfig(const std::string& config_file) {
  if (config_file.empty()) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    if (uri == nullptr || *uri == '\0') return {"", "Cyclone DDS defaults"};
    return {uri, uri};
  }
  std::error_code ec;
  const std::filesystem::path path = std::filesystem::absolute(config_file, ec);
  if (ec || std::filesystem::is_directory(path, ec)) {
    throw InvalidArgument(fmt::format("config_file: {}: cannot read (not a file)", config_file));
  }
  if (!std::ifstream(path)) {
    throw InvalidArgument(
        fmt::format("config_file: {}: cannot read ({})", config_file, std::strerror(errno)));
  }
  // Cyclone reads a comma-separated list of files and XML fragments.
  if (path.string().find(',') != std::string::npos) {
    throw InvalidArgument(fmt::format(
        "config_file: {}: a path without ',' expected (Cyclone splits its configuration at commas)",
        config_file));
  }
  // Described as CYCLONEDDS_URI would name the same file, so that both ways
  // to one configuration agree.
  const std::string uri = "file://" + path.string();
  return {uri, uri};
}

}  // namespace

/// One participant's hold on its domain.
struct DomainLease {
  explicit DomainLease(std::uint32_t domain_id) : domain_id_(domain_id) {}
  DomainLease(const DomainLease&) = delete;
  DomainLease& operator=(const DomainLease&) = delete;
  ~DomainLease() {
    DomainRegistry& registry = Registry();
    const std::lock_guard lock(registry.mutex);
    auto it = registry.domains.find(domain_id_);
    if (it == registry.domains.end() || --it->second.participants > 0) return;
    const dds_return_t rc = dds_delete(it->second.handle);
    if (rc < 0) Log().warn("dds_delete(domain {}): {}", domain_id_, dds_strretcode(rc));
    registry.domains.erase(it);
  }

  static std::unique_ptr<DomainLease> Acquire(std::uint32_t domain_id, const ConfigSource& config) {
    DomainRegistry& registry = Registry();
    const std::lock_guard lock(registry.mutex);
    auto it = registry.domains.find(domain_id);
    if (it != registry.domains.end()) {
      if (it->second.config != config.description) {
        throw InvalidArgument(fmt::format(
            "config_file: domain {} is already open in this process with {}; it cannot also use {}",
            domain_id, it->second.config, config.description));
      }
      ++it->second.participants;
      return std::make_unique<DomainLease>(domain_id);
    }
    const dds_entity_t handle =
        Check(dds_create_domain(domain_id, config.cyclone.c_str()),
              fmt::format("dds_create_domain(domain {}, config {})", domain_id, config.description));
    registry.domains[domain_id] = {handle, config.description, 1};
    return std::make_unique<DomainLease>(domain_id);
  }

 private:
  std::uint32_t domain_id_;
};

ParticipantState::~ParticipantState() {
  if (participant > 0) {
    const dds_return_t rc = dds_delete(participant);
    if (rc < 0) Log().warn("dds_delete(participant): {}", dds_strretcode(rc));
  }
  domain.reset();
}

}  // namespace internal

Participant::Participant(const ParticipantOptions& options) {
  if (options.domain_id > kMaxDomainId) {
    throw InvalidArgument(
        fmt::format("domain_id: {}: expected 0..{}", options.domain_id, kMaxDomainId));
  }
  const internal::ConfigSource config = internal::ResolveConfig(options.config_file);
  auto state = std::make_shared<internal::ParticipantState>();
  state->domain_id = options.domain_id;
  state->config_file = options.config_file;
  state->domain = internal::DomainLease::Acquire(options.domain_id, config);
  state->participant = internal::Check(dds_create_participant(options.domain_id, nullptr, nullptr),
                                       fmt::format("dds_create_participant(domain {})", options.domain_id));
  state_ = std::move(state);
}

std::uint32_t Participant::domain_id() const { return state_->domain_id; }
const std::string& Participant::config_file() const { return state_->config_file; }

}  // namespace gkplan::dds
