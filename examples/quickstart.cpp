// SPDX-License-Identifier: MIT
// A unicycle crosses four constant-velocity pedestrians with the reference composition of
// Algorithm 1. Prints the mode of every step and the ledger; exits 0 only if the goal is reached.
#include <cstdio>
#include <vector>

#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"

int main() {
  using Planner = coconav::CoCoNavPlanner<coconav::Unicycle>;
  coconav::UnicycleConfig robot_config;  // dt 0.2 s, |v| <= 1 m/s, |a| <= 1 m/s^2
  const coconav::Unicycle robot(robot_config);
  coconav::PlannerConfig config;  // H = 12, CPI at delta = 0.1, d_safe and epsilon defaults
  Planner planner(robot, coconav::ConstantVelocityPredictor{}, config);

  // Four pedestrians crossing the robot's straight path at 0.8-1.1 m/s.
  struct Walker {
    coconav::Vec2 p, v;
  };
  std::vector<Walker> walkers = {{{-3.0, 2.0}, {0.9, 0.0}},
                                 {{4.0, 3.5}, {-1.0, 0.0}},
                                 {{-4.0, 5.0}, {1.1, 0.1}},
                                 {{3.0, 6.5}, {-0.8, -0.1}}};
  std::vector<coconav::PedestrianObservation> seen(walkers.size());

  Planner::Input in;
  in.state << 0.0, 0.0, 1.5707963267948966, 0.0, 0.0;  // x, y, heading (north), v, omega
  in.reference.goal = coconav::Vec2(0.0, 9.0);
  in.reference.desired_speed_mps = 0.7;
  in.pedestrians = &seen;
  const double dt = robot.dt();
  bool reached = false;
  for (int k = 0; k < 300 && !reached; ++k) {
    for (std::size_t j = 0; j < walkers.size(); ++j) {
      seen[j].id = static_cast<coconav::TrackId>(j);
      seen[j].position = walkers[j].p;
      seen[j].radius_m = 0.25;
    }
    in.time_s = k * dt;
    const Planner::Report& r = planner.step(in);
    std::printf("k=%3d t=%5.1fs %-11s q1=%.2f q12=%.2f margin=%6.2f v=%.2f w=%+.2f%s\n", k,
                in.time_s, coconav::to_string(r.mode), r.q_eff[0], r.q_eff[11], r.selected.margin,
                r.command[0], r.command[1], r.no_certified_action ? " (no certified action)" : "");
    // The robot follows its own model; pedestrians walk straight.
    Eigen::Matrix<double, 5, 1> next;
    robot.step(in.state.data(), r.command.data(), next.data());
    in.state = next;
    for (Walker& w : walkers) w.p += w.v * dt;
    reached = (robot.position(in.state.data()) - in.reference.goal).norm() < 0.3;
  }
  const coconav::LedgerReport led = planner.ledger().report();
  std::printf(
      "\nledger: steps=%lld violations=%.3f bound=%.3f nominal=%lld contingency=%lld "
      "braking=%lld no-certified=%lld\n",
      static_cast<long long>(led.steps), led.violation_rate, led.bound,
      static_cast<long long>(led.nominal), static_cast<long long>(led.contingency),
      static_cast<long long>(led.braking), static_cast<long long>(led.no_certified));
  std::printf("%s\n", reached ? "goal reached" : "goal NOT reached");
  return reached ? 0 : 1;
}
