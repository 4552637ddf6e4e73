// SPDX-License-Identifier: Apache-2.0
// SIM on a static body tree allocates nothing (docs/benchmarks.md relies on
// it). Regression: StepInto used to fill a `modes` vector on every call, even
// though a static tree never reads it. This binary replaces the global
// operator new to count heap allocations, so it holds only these tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <utility>
#include <vector>

#include "core/bmdp/belief_mdp.h"
#include "core/scenarios/scenarios.h"
#include "test_problems.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// GCC sees the inlined free() of memory from operator new and warns, not
// knowing that this operator new is malloc.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

// Every unaligned form is replaced, not only the plain one: a form left out
// (std::stable_sort's buffer comes from the nothrow one) would come from the
// library's or AddressSanitizer's allocator and reach the free() below, which
// ASan reports as alloc-dealloc-mismatch (found by the asan-ci preset), and
// its allocations would not be counted.
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return ::operator new(size, tag);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace gkplan {
namespace {

using testing::At;
using testing::JointEdge;

/// Heap allocations made by `count` SIM calls of every candidate and every
/// action from the start state, after one warm-up round (which may grow the
/// per-thread scratch and `out`).
long AllocationsOfSimCalls(const BeliefMdp& mdp, int count) {
  State out;
  auto round = [&] {
    for (const GkGraph& graph : mdp.graphs()) {
      for (const Eigen::Vector3d& f : mdp.forces()) {
        mdp.simulator().StepInto(graph, mdp.start(), mdp.action_vertex(), 3.0 * f, &out);
      }
    }
  };
  round();
  const long before = g_allocations.load();
  for (int k = 0; k < count; ++k) round();
  return g_allocations.load() - before;
}

// The counter sees the nothrow and array forms too (std::stable_sort takes
// its buffer with the nothrow one); under AddressSanitizer this test is the
// regression for the alloc-dealloc-mismatch of a form left unreplaced.
TEST(SimAllocations, TheCounterSeesTheNothrowAndArrayForms) {
  const long before = g_allocations.load();
  // Called directly, not as new-expressions, which the optimiser may elide.
  void* raw = ::operator new(16, std::nothrow);
  void* array = ::operator new[](16);
  std::vector<std::pair<double, int>> v(64, {1.0, 0});
  std::stable_sort(v.begin(), v.end());
  EXPECT_GE(g_allocations.load() - before, 4);  // raw, array, v, the sort's buffer
  ::operator delete[](array);
  ::operator delete(raw, std::nothrow);
}

TEST(SimAllocations, StaticTreeScenariosSimulateWithoutAllocating) {
  for (const char* name : {"drawer", "cabinet", "fridge", "locked-cabinet"}) {
    const BeliefMdp mdp(MakeScenario(name).problem);
    for (const GkGraph& graph : mdp.graphs()) {
      ASSERT_NE(graph.static_tree(), nullptr) << name << ": expected static trees only";
    }
    EXPECT_EQ(AllocationsOfSimCalls(mdp, 5), 0) << name;
  }
}

// A slide carrying a hinge: the two-joint chain goes through the general
// (JᵀJ)⁺ step, not the single-joint shortcut.
TEST(SimAllocations, TwoJointChainOnAStaticTreeSimulatesWithoutAllocating) {
  Problem p;
  p.vertices.push_back(Vertex{"w", At(0, 0, 0), true});
  p.vertices.push_back(Vertex{"s", At(0.2, 0, 0), false});
  p.vertices.push_back(Vertex{"d", At(0.2, 0.3, 0), false});
  Mechanism m;
  m.name = "slide-then-hinge";
  m.edges.push_back(JointEdge("slide", "w", "s", JointType::kPrismatic, Eigen::Vector3d::UnitX(),
                              Eigen::Vector3d::Zero(), -0.5, 0.5));
  m.edges.push_back(JointEdge("hinge", "s", "d", JointType::kRevolute, Eigen::Vector3d::UnitZ(),
                              Eigen::Vector3d::Zero(), -1.5, 1.5));
  p.candidates.push_back(m);
  p.goal.vertex = "d";
  p.goal.displacement = 0.2;
  const BeliefMdp mdp(p);
  ASSERT_NE(mdp.graphs()[0].static_tree(), nullptr);
  EXPECT_EQ(AllocationsOfSimCalls(mdp, 5), 0);
}

}  // namespace
}  // namespace gkplan
