// The robot as immutable data: parsed and validated once by load_model(), then shared
// read-only by every simulation (and every thread). Nothing here changes during a run;
// the per-run scratch lives in Workspace (workspace.hpp).
//
// Conventions: SI units; world frame x forward (jump direction), y up, ground at y = 0;
// angles counter-clockwise positive. A body's pose is (x, y, theta) of its CoM and the
// rotation of its frame. A revolute joint's angle is q = theta_child - theta_parent, so
// q = 0 when the two frames are aligned.
// The model file gives points in each body's own frame; the loader stores every point of
// a compiled element (joints, springs, contacts, foot) relative to the body's CoM, which is
// what the dynamics uses. Body::points and Body::outline stay in the body frame.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace jumpsim {

using Vec2 = Eigen::Vector2d;

struct NamedPoint {
  std::string name;
  Vec2 local;  // body frame, m
};

struct Body {
  std::string name;
  double mass = 0;     // kg
  double inertia = 0;  // kg m^2, about the CoM
  Vec2 com = Vec2::Zero();           // body frame, m
  std::vector<NamedPoint> points;    // body frame, m
  std::vector<Vec2> outline;         // polygon vertices, body frame, m (contact + drawing)
  bool has_initial_angle = false;    // absolute pitch imposed at t = 0 (for models whose
  double initial_angle = 0;          // closures do not fix it, e.g. a pendulum)
};

struct Joint {  // revolute
  std::string name;
  int parent = -1, child = -1;
  Vec2 parent_point = Vec2::Zero(), child_point = Vec2::Zero();  // in each body's frame
  bool has_initial_angle = false;
  double initial_angle = 0;  // rad, q = theta_child - theta_parent at t = 0
  double angle_guess = 0;    // rad, start of the assembly when the closures set the angle (picks the branch)
};

// q_joint = ratio * q_driver + offset: a one-degree-of-freedom linkage (the Stephenson six-bar
// as a straight-line leg) reduced to the angle relation it imposes.
struct Coupling {
  std::string name;
  int joint = -1, driver = -1;
  double ratio = 0, offset = 0;
};

struct LinearSpring {  // point to point; tension positive
  std::string name;
  int body_a = -1, body_b = -1;
  Vec2 point_a = Vec2::Zero(), point_b = Vec2::Zero();  // each in its body's frame
  double stiffness = 0, natural_length = 0, damping = 0;  // N/m, m, N s/m
};

// Torque on the child (reaction on the parent): preload + stiffness (rest_angle - q) - damping qdot.
struct TorsionSpring {
  std::string name;
  int joint = -1;
  double stiffness = 0, rest_angle = 0, preload = 0, damping = 0;  // N m/rad, rad, N m, N m s/rad
};

// A one-sided joint limit. side = +1 keeps q <= limit, side = -1 keeps q >= limit.
// Reaching it is a plastic impact; lock = true welds the joint there for good
// (the leg at full extension, locked to the rear frame).
struct JointStop {
  std::string name;
  int joint = -1;
  double limit = 0;
  int side = +1;
  bool lock = true;
};

struct BodyPoint {
  std::string name;  // "body.point" or "body.outline[i]"
  int body = -1;
  Vec2 local = Vec2::Zero();
};

struct Foot {
  BodyPoint point;
  double mu = 0.8;  // static friction coefficient; exceeding the cone ends the run as "slip"
};

// What opens the switch: the leg squeezing it when a joint angle crosses a value, or a time.
struct ReleaseTrigger {
  int joint = -1;  // -1: trigger on time
  double angle = 0;
  double time = 0;
};

// The elastic passive joint: a revolute joint O between `body` and `module` (rear frame +
// leg), held shut by a switch, with a linear spring from C (module) to D (body).
// Geometry follows the paper's eq. (1)-(3): the module's frame has its origin at O and is
// aligned with the body's frame while the switch is shut; D = O + l_od e(d_angle) on the
// body, C = O + l_oc e(d_angle + phi0) on the module, so phi, the angle from OD to OC, is
// phi0 + sense (theta_module - theta_body), with C at d_angle + sense phi0. Opening is phi
// growing, which stretches the spring: the module turning counter-clockwise relative to the
// body for sense = +1 (the paper's M_A on the leg), clockwise for sense = -1; phi0 is a
// one-sided stop and the switch relocks when phi returns to it.
// By default the module's frame origin is O, so moving O moves the whole module with it.
// With module_origin given, the module's frame origin sits at that fixed point of the body
// frame (while shut) and O is only the axis: moving O moves the pivot (and the spring's C
// and D, which are placed relative to O) but no mass, so the rigid robot does not change;
// this is what moving the revolute joint's frames does in a CAD-derived multibody model.
struct Epj {
  bool enabled = true;
  int body = -1, module = -1;
  double joint_x = 0, joint_y = 0;  // m, O in the body frame (x from its rear end, y from its lowest point)
  double stiffness = 0;             // N/m
  double natural_length = 0;        // m, L0
  double damping = 0;               // N s/m
  double l_oc = 0, l_od = 0;        // m
  double d_angle = 0;               // rad, direction of OD in the body frame
  double phi0 = 0;                  // rad
  double sense = +1;                // +1: opens counter-clockwise (module relative to body), -1: clockwise
  ReleaseTrigger release;
  bool has_module_origin = false;   // false: the module's frame origin is O
  Vec2 module_origin = Vec2::Zero();  // m, body frame: the module's frame origin while shut

  Vec2 joint_point() const { return {joint_x, joint_y}; }
  // O in the module's own frame (its frame is aligned with the body's while shut).
  Vec2 module_joint_point() const { return has_module_origin ? Vec2(joint_point() - module_origin) : Vec2(Vec2::Zero()); }
};

// dopri5: the explicit Dormand-Prince 5(4) with its continuous extension (explicit_rk.hpp),
//        the events located on the interpolant; the default. The equations are not stiff, and
//        its steps cost no solver overhead beyond the right-hand sides (see docs/performance.md).
// adams: CVODE's variable-order (up to 12) Adams-Moulton; the most accurate per right-hand
//        side, and the reference the tests compare against.
// bdf:   CVODE's BDF with projection onto the constraint manifold after every step, for
//        models made stiff by very stiff springs or dampers.
enum class IntegrationMethod { dopri5, adams, bdf };

// What dopri5 integrates. joint: per mode, the joint (minimal) coordinates of the tree of
// bodies rooted at the foot (joint_coordinates.hpp), the few closures the tree cannot
// express as multiplier rows; maximal: every body's (x, y, theta) with the constraint forces
// of all rows, as CVODE's methods always do.
enum class Coordinates { joint, maximal };

struct SolverSettings {
  IntegrationMethod method = IntegrationMethod::dopri5;
  Coordinates coordinates = Coordinates::joint;  // dopri5 only
  // The accuracy that matters is absolute: a position error of 1e-10 m means the same on a
  // 5 cm leg in stance as on a body 1 m down the flight, and an angle of 2 rad is no reason to
  // resolve it 20 times more coarsely than one of 0.1 rad. So the error is controlled by the
  // absolute tolerances and rtol is only a floor far below them. They bound the integrator's
  // estimate of each step's local error. Dormand-Prince's estimate is that of its embedded
  // 4th-order solution while it carries on with the 5th-order one, so its error is far below
  // them: at the prototype's 1e-9 m and 1e-7 m/s omega_final of its variants is within 4e-8
  // rad/s of a converged run (OmegaFinalIsWithin1e7OfTheTightReference); at 100x these
  // defaults (10x CVODE's former ones), a backward flip with the module on a stop was 4e-7 off. CVODE's Adams estimates the
  // error of the solution it keeps and needs tolerances 10 to 100 times tighter for as much.
  double rtol = 1e-11;
  double atol_position = 3e-10;  // m and rad
  double atol_velocity = 1e-7;   // m/s and rad/s
  // CVODE's safety factor on the corrector's convergence test (CVodeSetNonlinConvCoef; its own
  // default is 0.1). At 1 the fixed-point corrector stops once its change is within the local
  // error tolerance, which is nearly always after one iteration, so an Adams step costs one
  // right-hand side instead of two; the local error test still guards every step.
  double nonlinear_convergence_coefficient = 1.0;
  double t_max = 2.0;            // s, simulated time limit
  double max_step = 0.0;         // s, 0 = no limit
  long max_steps = 200000;       // integrator steps in one phase (counted by jumpsim)
  // Integrator steps and events of the whole run: a bound on the work of one point, so that no
  // model (a geometry that makes the steps creep, a contact that chatters) can stall a sweep.
  // Either limit ends the run with status timeout.
  long max_total_steps = 2000000;
  double projection_tol = 1e-12; // m, position constraint residual after projection
};

struct OutputSettings {
  int body = -1;               // whose take-off rate is omega_takeoff_body
  int leg = -1;                // whose take-off rate is omega_takeoff_leg
  double trajectory_step = 1e-3;  // s
};

struct Model {
  std::string source;  // file it came from, for messages
  double gravity = 9.81;  // m/s^2
  std::vector<Body> bodies;
  std::vector<Joint> joints;  // joints[epj_joint] is the EPJ's revolute joint
  std::vector<Coupling> couplings;
  std::vector<LinearSpring> springs;
  std::vector<TorsionSpring> torsion_springs;
  std::vector<JointStop> stops;
  std::vector<BodyPoint> contacts;          // unilateral ground contact candidates
  std::vector<int> initial_contacts;        // indices into contacts, on the ground at t = 0
  Foot foot;
  Epj epj;
  int epj_joint = -1;
  LinearSpring epj_spring;  // the EPJ's spring CD compiled from Epj (a = module at C, b = body at D)
  double ground_x_foot = 0;  // m, where the foot is pinned
  SolverSettings solver;
  OutputSettings outputs;
  Eigen::VectorXd initial_q;  // assembled pose at t = 0 (assemble.hpp), robot at rest

  bool has_epj() const { return epj_joint >= 0; }
  int dof_coordinates() const { return 3 * static_cast<int>(bodies.size()); }
  double total_mass() const;
  int body_index(const std::string& name) const;  // -1 if none
  int joint_index(const std::string& name) const;
};

}  // namespace jumpsim
