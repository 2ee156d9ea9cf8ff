// SPDX-License-Identifier: MIT
// Example 02: bring your own dynamics and predictor.
//
// What it shows: CoCoNavPlanner is a template on the robot model and the pedestrian predictor.
// Here the robot is the shipped DoubleIntegrator (state x, y, vx, vy; control ax, ay), which is
// acceleration-commanded: the default ContingencyPolicy only knows "hold" for it, so we
// specialize the policy to also offer "slow" and a straight brake (docs/certification.md). The
// predictor is our own: a damped-velocity model written as a plain struct.
//
// Check: the goal is reached past three pedestrians and the ledger reports zero pathwise
// failures (steps that Theorem 1's proof says cannot happen). Exits 0 when both hold.
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "coconav/models/double_integrator.hpp"
#include "coconav/planner.hpp"

// 1) Contingencies for an acceleration-commanded robot. The library clamps u to the box after.
template <>
struct coconav::ContingencyPolicy<coconav::DoubleIntegrator> {
  static bool command(const coconav::DoubleIntegrator& d, const coconav::ContingencyRequest& req,
                      const double* x0, const double* u_prev, const double* x, int /*t*/,
                      double* u) noexcept {
    using D = coconav::DoubleIntegrator;
    switch (req.kind) {
      case coconav::ContingencyKind::kHold:  // repeat the last acceleration
        if (u_prev == nullptr) return false;
        u[D::kAx] = u_prev[D::kAx];
        u[D::kAy] = u_prev[D::kAy];
        return true;
      case coconav::ContingencyKind::kSlow:  // drive the velocity towards scale * v0
        u[D::kAx] = (req.scale * x0[D::kVx] - x[D::kVx]) / d.dt();
        u[D::kAy] = (req.scale * x0[D::kVy] - x[D::kVy]) / d.dt();
        return true;
      case coconav::ContingencyKind::kStraightBrake:
        d.stop_control(x, u);
        return true;
      default:  // "turning" has no meaning for this model: the candidate is absent
        return false;
    }
  }
};

// 2) A user predictor: the last observed velocity, decaying by `damping` per step (people slow
// down and turn more than a constant-velocity model assumes). Stateless, allocation-free.
struct DampedVelocityPredictor {
  double damping = 0.9;  // velocity factor per planning step, in (0, 1]
  bool operator()(const coconav::TrackHistory& tracks, coconav::Forecast& out) const {
    for (int i = 0; i < tracks.size(); ++i) {
      const int j = out.add(tracks.id(i), tracks.radius(i));
      if (j < 0) return false;  // out is full: the planner treats the forecast as incomplete
      const coconav::Vec2 y = tracks.position(i, 0);
      coconav::Vec2 v = tracks.length(i) >= 2 ? coconav::Vec2(y - tracks.position(i, 1))
                                              : coconav::Vec2::Zero();  // metres per step
      coconav::Vec2 p = y;
      for (int tau = 1; tau <= out.horizon(); ++tau) {
        v *= damping;
        p += v;
        out.at(j, tau) = p;
      }
    }
    return true;
  }
};

// 3) The contracts are checked at compile time (the planner checks them too).
static_assert(coconav::is_dynamics_v<coconav::DoubleIntegrator>, "dynamics contract");
static_assert(coconav::is_predictor_v<DampedVelocityPredictor>, "predictor contract");

int main() {
  using Robot = coconav::DoubleIntegrator;
  using Planner = coconav::CoCoNavPlanner<Robot, DampedVelocityPredictor>;
  const Robot robot(coconav::DoubleIntegratorConfig{});  // dt 0.2 s, |a| <= 1 m/s^2 per axis
  coconav::PlannerConfig config;                         // H = 12, CPI at delta = 0.1
  // Shared, loaded machines can preempt a solve: allow a generous hard deadline here.
  config.deadline_s = 0.5;
  Planner planner(robot, DampedVelocityPredictor{}, config);

  struct Walker {
    coconav::Vec2 p, v;  // m, m/s
  };
  std::vector<Walker> walkers = {
      {{-3.0, 2.5}, {0.8, 0.0}}, {{3.5, 4.5}, {-0.9, 0.05}}, {{0.5, 7.5}, {0.0, -0.5}}};
  std::vector<coconav::PedestrianObservation> seen(walkers.size());

  Planner::Input in;
  in.state << 0.0, 0.0, 0.0, 0.0;  // at rest at the origin
  in.reference.goal = coconav::Vec2(0.0, 10.0);
  in.reference.desired_speed_mps = 0.7;
  in.pedestrians = &seen;
  const double dt = robot.dt();
  bool reached = false;
  int k = 0;
  for (; k < 400 && !reached; ++k) {
    for (std::size_t j = 0; j < walkers.size(); ++j)
      seen[j] = {static_cast<coconav::TrackId>(j), walkers[j].p, 0.25};
    in.time_s = k * dt;
    const Planner::Report& r = planner.step(in);
    if (k % 10 == 0)
      std::printf("k=%3d pos=(%5.2f,%5.2f) %-11s q1=%.2f margin=%6.2f\n", k, in.state[0],
                  in.state[1], coconav::to_string(r.mode), r.q_eff[0], r.selected.margin);
    Eigen::Vector4d next;
    robot.step(in.state.data(), r.command.data(), next.data());  // the robot follows its model
    in.state = next;
    for (Walker& w : walkers) w.p += w.v * dt;
    reached = (robot.position(in.state.data()) - in.reference.goal).norm() < 0.3;
  }

  const coconav::LedgerReport led = planner.ledger().report();
  std::printf(
      "\nledger: steps=%lld violation rate=%.3f bound=%.3f nominal=%lld contingency=%lld "
      "braking=%lld no-certified=%lld pathwise failures=%lld\n",
      static_cast<long long>(led.steps), led.violation_rate, led.bound,
      static_cast<long long>(led.nominal), static_cast<long long>(led.contingency),
      static_cast<long long>(led.braking), static_cast<long long>(led.no_certified),
      static_cast<long long>(led.pathwise_failures));
  std::printf("%s after %d steps\n", reached ? "goal reached" : "goal NOT reached", k);
  return reached && led.pathwise_failures == 0 ? 0 : 1;
}
