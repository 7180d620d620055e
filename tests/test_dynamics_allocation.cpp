// The right-hand side, the guards (and the root functions made of them) and the projection must not touch the heap: a sweep runs
// them millions of times per thread. Counts every malloc of this thread while they run,
// by interposing malloc (glibc exports the real one as __libc_malloc). Sanitizer builds
// interpose malloc themselves, so there the test is skipped.
#include "core/dynamics.hpp"
#include "core/events.hpp"
#include "core/joint_coordinates.hpp"
#include "core/simulate.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdlib>

#ifndef JUMPSIM_SANITIZED
namespace {
thread_local long allocations = 0;
thread_local bool counting = false;
}  // namespace

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  if (counting) ++allocations;
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  if (counting) ++allocations;
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  if (counting) ++allocations;
  return __libc_realloc(p, n);
}
}
#endif

namespace jumpsim {
namespace {

TEST(DynamicsAllocation, RightHandSideGuardsAndProjectionAllocateNothing) {
#ifdef JUMPSIM_SANITIZED
  GTEST_SKIP() << "malloc is the sanitizer's in this build";
#else
  const Model m = test::model_from(test::prototype_document());
  Workspace ws(m);
  HybridState h;
  Eigen::VectorXd q = m.initial_q, v = Eigen::VectorXd::Zero(ws.n);
  v.setConstant(0.1);  // a moving state, so that every velocity term is exercised
  std::vector<double> g(guard_table(m).count), rates(guard_table(m).count);
  // Warm up: a first evaluation may size nothing, but make sure the mode is set.
  rearm_guards(ws, h, q);
  RootSlots slots;  // listed at a phase's start, which may allocate
  list_root_slots(ws, h, slots);
  std::vector<double> root_values(slots.count());
  ASSERT_TRUE(solve_dynamics(ws, q, v));
  Eigen::VectorXd qp = q, vp = v;
  // The right-hand side in joint coordinates and the forward kinematics of the root functions.
  const JointCoordinates& jc = ws.joint_coordinates();  // built at a phase's start, which allocates
  ASSERT_TRUE(jc.supported);
  std::vector<double> z(jc.count), zdot(jc.count), zddot(jc.count);
  joint_state(m, jc, q, v, z.data(), zdot.data());
  Eigen::VectorXd qz = q, vz = v;
  counting = true;
  allocations = 0;
  for (int i = 0; i < 10; ++i) {
    solve_dynamics(ws, q, v);
    evaluate_guards(ws, h, 0.0, q, v, g.data(), nullptr, rates.data());
    gather_root_slots(slots, g.data(), rates.data(), h.armed.data(), root_values.data());
    project_state(ws, qp, vp, 1e-12);
    solve_joint_dynamics(ws, z.data(), zdot.data(), zddot.data());
    maximal_state(m, ws.joint, z.data(), zdot.data(), qz, vz);
  }
  counting = false;
  EXPECT_EQ(allocations, 0) << "heap allocations in the integration hot path";
  // The check itself must be able to fail: a fresh vector allocates.
  counting = true;
  allocations = 0;
  { Eigen::VectorXd scratch(1000); scratch.setZero(); EXPECT_EQ(scratch.size(), 1000); }
  counting = false;
  EXPECT_GT(allocations, 0);
#endif
}

}  // namespace
}  // namespace jumpsim
