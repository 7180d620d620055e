// The hybrid events as named guard/reset pairs (witness functions). Every guard is a
// SUNDIALS root function that fires on a decreasing zero crossing; what it watches depends
// on the mode:
//
//   guard         mode                      watches                      reset
//   epj           switch shut               trigger joint angle (or t)   release: stop at phi0 (one-sided)
//                 held at the stop          stop moment                  open: spring-loaded revolute
//                 open                      phi - phi0                   relock: plastic impact, weld
//   contact k     on the ground             normal force                 lift off
//                 off the ground            height of the point          touch: plastic impact (landing once airborne)
//   stop s        free                      distance to the limit        hit: plastic impact, lock or hold
//                 held                      stop moment                  leave the stop
//   foot          pinned                    normal force                 lift off (take-off once nothing else touches)
//                 free                      height                       touch again / landing
//   slip +/-      foot pinned               mu N -/+ T                   end the run: status slip
//   apex          airborne                  CoM vertical velocity        record the apex (no reset)
//
// A distance guard (height of a point, distance to a stop, phi - phi0) is armed only once
// the distance exceeds kArmDistance. Right after a reset releases it the distance is zero
// (a contact lifts off with zero velocity and its height grows like t^3), and integration
// error of ~1e-10 would fake a touchdown at once. While disarmed its guard is
// d + kPenetration: strictly positive after the reset, it fires only if the point comes
// back down below -kPenetration (a grazing return, treated as a touch). Arming is not an
// event: it is checked at the end of every integration step (arm_risen_guards), so it costs
// no root search, and it leaves the guard's sign alone (d + kPenetration and d are both
// positive there). Armed, the guard is d itself, so a real touchdown is found exactly at
// d = 0. A point that rises clear and comes back within one step is caught by the
// disarmed guard, kPenetration deep, and projected back onto the ground by the touch.
#pragma once

#include "mode.hpp"
#include "outputs.hpp"
#include "workspace.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace jumpsim {

constexpr double kArmDistance = 1e-6;   // m or rad
constexpr double kPenetration = 1e-8;   // m or rad
constexpr double kStepForceMargin = 1e-3;  // N or N m

struct GuardTable {
  int epj = 0;
  int contact0 = 1;
  int stop0 = 0;
  int foot = 0;
  int slip_forward = 0, slip_backward = 0;
  int apex = 0;
  int count = 0;
};
GuardTable guard_table(const Model& model);

// Run-level facts that are not constraints.
struct HybridState {
  bool airborne = false;        // no contact with the ground any more (take-off happened)
  double trigger_sign = 1.0;    // makes the EPJ trigger guard positive at t = 0
  std::vector<std::uint8_t> armed;  // per guard; meaningful for distance guards
  bool terminal = false;
  Status status = Status::ok;
  std::string message;
};

// Guard values at (t, q, v). Solves for the constraint forces when a guard needs one, unless
// step_forces is given and every guard computed from it is farther than kStepForceMargin
// from zero. step_forces are the forces of the right-hand side CVODE evaluated last at this
// t: at a step's end, those of the step's predicted state, which differ from the forces at
// the corrected state (q, v) by the forces' sensitivity times the corrector's correction,
// of the order of the integration tolerance (at most ~1e-9 N on the prototype, see
// tests/test_events.cpp). So such a guard has the exact guard's sign, and a guard close to
// zero, where the sign and the root search need the exact value, is solved for. This saves
// one constraint solve per step while something touches the ground.
// rates (if given) gets the time derivative of every distance guard of the mode.
// Returns the smallest magnitude of a guard computed from forces (HUGE_VAL if the mode has
// none, 0 if the forces could not be solved).
// rotations (if given) are those of q, already computed.
double evaluate_guards(Workspace& ws, const HybridState& h, double t, const Eigen::VectorXd& q,
                       const Eigen::VectorXd& v, double* out, const Eigen::VectorXd* step_forces = nullptr,
                       double* rates = nullptr, const Rotations* rotations = nullptr);

// The root functions CVODE watches in one phase. Each is the lowest of a set of guards of
// one kind: the heights of the contacts off the ground, the normal forces of those on it,
// the distances of the free stops to their limits, the moments of the stops that hold, the
// two slip margins; the EPJ, the foot and the apex have one each. CVODE's root check is a
// loop over its root functions at every step, so its cost no longer grows with the points
// of the outline. The lowest of a set crosses zero when the first of its guards does, so the
// events are those of one root function per guard; fired_guards tells which fired. Guards
// that cannot fire in the mode (a disabled or relocked EPJ, a locked stop, a free stop on a
// welded joint, the slips once the foot is up, the apex before take-off) are left out.
//
// CVODE sees a root only where a root function changes sign between two step ends, so a
// distance that dips below zero and comes back within one step (a grazing touch, a relock
// whose module barely reaches phi0) would go unseen, and whether it is seen would depend on
// where the steps fall. So every slot of distances also has a closest-approach slot after
// the guard slots: minus the rate of its lowest distance, which falls through zero where
// that distance is at a minimum. At such a root the distance is either still positive (a
// near miss: nothing happens) or not, and then the crossing lies between the step's start
// and the minimum, where the simulator locates it on CVODE's interpolant. While the lowest
// distance is disarmed (just released by a reset, not yet kArmDistance clear) its slot is
// off, at kApproachOff < 0: the released distance's rate is zero to rounding at the reset, and
// its sign would make a spurious minimum there (a dip of a disarmed distance is the
// disarmed guard's, d + kPenetration). Negative, the value an armed distance that moves away
// has, so that arming it changes no sign.
// At most one guard slot per kind: the EPJ, heights, normal forces, free stops, stop moments,
// the foot, the slips, the apex.
constexpr int kMaxGuardSlots = 8;

struct RootSlots {
  std::vector<int> begin;     // guard slot s holds members[begin[s]] .. members[begin[s + 1] - 1]
  std::vector<int> members;   // guard indices (GuardTable)
  std::vector<int> approach;  // closest-approach slot guard_slots() + i watches guard slot approach[i]
  std::vector<int> forces;    // the guards computed from constraint forces (normal forces, moments, slips)
  int guard_slots() const { return static_cast<int>(begin.size()) - 1; }
  int count() const { return guard_slots() + static_cast<int>(approach.size()); }
  bool grouped(int s) const { return begin[s + 1] - begin[s] > 1; }
};

// The slots of the current mode (at a phase's start; reuses the slots' storage).
void list_root_slots(const Workspace& ws, const HybridState& h, RootSlots& slots);

// The member of guard slot s with the lowest value.
int lowest_member(const RootSlots& slots, int s, const double* guards);

// out[s] = the lowest of guard slot s's guard values, and minus the rate of that lowest
// guard for a closest-approach slot, kApproachOff if that guard is disarmed (guards, rates and
// armed: indexed by GuardTable).
constexpr double kApproachOff = -1.0;
void gather_root_slots(const RootSlots& slots, const double* guards, const double* rates, const std::uint8_t* armed,
                       double* out);

// The guards behind the guard slots CVODE reports (roots: per slot, non-zero where it
// fired), fired[g] = 1, the others 0: a slot of one guard fires it; a grouped slot fires each
// of its guards at or below zero at the root (guards: their values there, needed only if a
// grouped slot fired), such as every contact that reached the ground with the first. The
// closest-approach slots fire no guard.
void fired_guards(const RootSlots& slots, const int* roots, const double* guards, std::vector<std::uint8_t>& fired);

// Arms every distance guard of the current mode whose distance is clear of zero and
// disarms the others (after a reset, or at the start).
void rearm_guards(const Workspace& ws, HybridState& h, const Eigen::VectorXd& q);

// Arms the disarmed distance guards whose distance has reached kArmDistance, from the guard
// values at the end of an integration step (evaluate_guards: a disarmed guard's value is
// d + kPenetration); armed guards stay armed.
void arm_risen_guards(HybridState& h, const double* guards);

// The guard that only observes: the apex. It changes neither the mode nor the state, so
// integration carries on without a restart.
bool is_observer(const Workspace& ws, int g);

// Applies the reset of guard g at time t; returns true if it needs a plastic impact.
// Appends the event to r.events. Observer guards (apex) only record.
bool apply_reset(Workspace& ws, HybridState& h, int g, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                 Result& r);

// After a reset: a plastic impact on the new constraint set (if asked), then the force
// check. Unilateral constraints whose impulse or force would pull are released, one at a
// time, until every remaining one pushes. Updates v, the dissipated energy and the events.
// A touch by a disarmed guard (a held contact or foot whose guard is still disarmed) is a
// point that came back before it had risen kArmDistance clear: its impact releases nothing,
// since a contact released there could not rise clear either. Otherwise two contacts of a
// rocking body would hand the load to each other for ever in the disarmed band (each touch
// kPenetration deep and projected back up) instead of the body coming to rest; this way
// rocking is followed until its amplitude falls below kArmDistance, and the force check then
// releases only a contact that pulls.
void settle(Workspace& ws, HybridState& h, double t, Eigen::VectorXd& q, Eigen::VectorXd& v, bool impact, Result& r);

// The system's CoM, its velocity and the angular momentum about it.
struct Momentum {
  Vec2 com, com_velocity, linear;
  double angular = 0;
};
Momentum momentum(const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v);

}  // namespace jumpsim
