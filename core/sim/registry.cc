// SPDX-License-Identifier: Apache-2.0
// The SIM backend registry (core/sim/simulator.h). Core knows only the
// kinematic backend; others register their factories at start-up.
#include <map>
#include <mutex>
#include <utility>

#include "core/sim/simulator.h"
#include "core/util/format.h"

namespace gkplan {
namespace {

struct Registry {
  std::mutex mutex;
  std::map<SimBackend, SimulatorFactory> factories;
};

Registry& GetRegistry() {
  static Registry registry;
  return registry;
}

}  // namespace

const char* SimBackendName(SimBackend backend) {
  switch (backend) {
    case SimBackend::kKinematic: return "KINEMATIC";
    case SimBackend::kBullet: return "BULLET";
  }
  return "UNKNOWN";
}

void RegisterSimulatorBackend(SimBackend backend, SimulatorFactory factory) {
  Registry& registry = GetRegistry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  registry.factories[backend] = std::move(factory);
}

bool HasSimulatorBackend(SimBackend backend) {
  if (backend == SimBackend::kKinematic) return true;
  Registry& registry = GetRegistry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  return registry.factories.count(backend) != 0;
}

std::unique_ptr<Simulator> MakeSimulator(SimBackend backend, const SimulatorSettings& settings) {
  SimulatorFactory factory;
  {
    Registry& registry = GetRegistry();
    const std::lock_guard<std::mutex> lock(registry.mutex);
    const auto it = registry.factories.find(backend);
    if (it != registry.factories.end()) factory = it->second;
  }
  if (factory) return factory(settings);
  if (backend == SimBackend::kKinematic) return MakeKinematicSimulator(settings.step);
  throw BackendUnavailable(Format(
      "options.sim = {}: this simulator backend is not available in this binary (it was built or started "
      "without it; use KINEMATIC, or a gkplan-server or gkplan CLI that links gkplan_bullet)",
      SimBackendName(backend)));
}

}  // namespace gkplan
