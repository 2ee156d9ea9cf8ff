// SPDX-License-Identifier: MIT
// libFuzzer target: a sequence of CoCoNavPlanner<Unicycle>::step() cycles decoded from the
// input: configuration (ConfigError allowed at construction only), then per cycle the time
// step (may repeat, go back, be NaN), the robot state (may be NaN/inf/huge), pedestrians (ids
// from a small range: duplicates and reuse; positions anywhere, NaN included), obstacles and
// the goal. The robot follows the model with the returned command. Aborts if an uncertified
// nominal is executed, a command is not finite, or the report contradicts itself.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"
#include "fuzz_support.hpp"

namespace {

using coconav::fuzz::any_double;
using coconav::fuzz::mostly_in;
using Planner = coconav::CoCoNavPlanner<coconav::Unicycle>;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  coconav::UnicycleConfig uc;
  uc.dt_s = in.ConsumeBool() ? 0.2 : mostly_in(in, 0.05, 0.5);
  uc.v_max_mps = in.ConsumeBool() ? 1.0 : mostly_in(in, 0.1, 2.0);
  coconav::PlannerConfig pc;
  pc.horizon = in.ConsumeIntegralInRange<int>(0, 12);
  pc.max_pedestrians = in.ConsumeIntegralInRange<int>(0, 12);
  pc.history_length = in.ConsumeIntegralInRange<int>(0, 8);
  pc.relevance_radius_m = in.ConsumeBool() ? 5.0 : mostly_in(in, 0.0, 20.0);
  // exception_radius_m keeps its default (2.5 m), so that the stored inputs decode as before;
  // with the fuzzed relevance radius it is the narrower one or capped.
  pc.initial_radius_rate_mps = in.ConsumeBool() ? 0.3 : mostly_in(in, 0.0, 1.0);
  pc.calibrator.method =
      static_cast<coconav::CalibratorMethod>(in.ConsumeIntegralInRange<int>(0, 2));
  pc.certifier.d_safe_m = in.ConsumeBool() ? 0.1 : mostly_in(in, 0.0, 0.5);
  pc.verify = true;
  // Theorem 1 assumes the relevance radius exceeds d_safe + R_r + R_j + (pedestrian + robot
  // speed) dt (docs/guarantees.md): relevance is judged on centre distances, so a pedestrian
  // whose body radius leaves less than one step's reach inside the relevance radius can violate
  // the clearance without being in J_k. Walkers step at most 0.2 * sqrt(2) < 0.3 m per cycle.
  // The condition is evaluated every cycle with the walkers' current radii; where it fails the
  // pathwise inequality is not checked. The exception radius (B) is judged on the one-step
  // forecast, which constant velocity places up to one more step (0.3 m) from the last
  // observation.
  const double reach_without_body =
      pc.certifier.d_safe_m + pc.certifier.robot_radius_m + 0.3 + uc.v_max_mps * uc.dt_s;
  const double exception_reach_without_body = reach_without_body + 0.3;
  // Bounded work per cycle, and no wall clock: the run is reproducible from the bytes.
  pc.mpc.max_iterations = in.ConsumeIntegralInRange<int>(0, 4);
  pc.mpc.time_budget_s = std::numeric_limits<double>::infinity();
  pc.deadline_s =
      in.ConsumeIntegralInRange<int>(0, 7) == 0 ? 1e-12 : std::numeric_limits<double>::infinity();
  std::unique_ptr<coconav::Unicycle> robot;
  std::unique_ptr<Planner> planner;
  try {
    robot = std::make_unique<coconav::Unicycle>(uc);
    planner = std::make_unique<Planner>(
        *robot,
        coconav::ConstantVelocityPredictor(
            coconav::ConstantVelocityConfig{pc.history_length, pc.horizon}),
        pc);
  } catch (const coconav::ConfigError&) {
    return 0;
  }

  Planner::Input input;
  input.state << 0.0, 0.0, 0.0, 0.0, 0.0;
  input.reference.goal = coconav::Vec2(5.0, 0.0);
  input.reference.desired_speed_mps = 0.8;
  std::vector<coconav::PedestrianObservation> peds;
  peds.reserve(24);
  // Eight walkers (id = index) with a fixed body radius, moving at most 0.3 m per cycle:
  // the setting of Theorem 1. Hostile events below break it on purpose.
  struct Walker {
    coconav::Vec2 p;
    double radius_m;
  };
  std::vector<Walker> walkers(8);
  for (Walker& w : walkers) {
    w.p = coconav::Vec2(in.ConsumeFloatingPointInRange<double>(-6.0, 6.0),
                        in.ConsumeFloatingPointInRange<double>(-6.0, 6.0));
    w.radius_m = in.ConsumeFloatingPointInRange<double>(0.0, 0.6);
  }
  coconav::StaticObstacles obstacles;
  input.pedestrians = &peds;
  double t = 0.0;
  std::int64_t cycles = 0;
  bool previous_n = false;
  coconav::Mode previous_mode = coconav::Mode::kBraking;
  bool previous_tampered = false;
  bool previous_broken = false;
  bool previous_followed = true;
  bool previous_radius_condition = false;

  while (in.remaining_bytes() > 0 && cycles < 40) {
    switch (in.ConsumeIntegralInRange<int>(0, 15)) {
      case 0:
        t -= 1.0;
        break;
      case 1:
        break;  // repeated stamp
      case 2:
        t = any_double(in, 100.0);
        break;
      default:
        t += uc.dt_s;
    }
    input.time_s = t;
    Eigen::Matrix<double, 5, 1> state = input.state;
    const bool tampered = in.ConsumeIntegralInRange<int>(0, 15) == 0;
    if (tampered) state(in.ConsumeIntegralInRange<int>(0, 4)) = any_double(in, 100.0);
    Planner::Input cycle_input = input;
    cycle_input.state = state;
    // Walkers step by at most 0.3 m and may be occluded; hostile events: a teleport or a
    // changed radius (both outside the assumptions of Theorem 1), a NaN position, a duplicate.
    peds.clear();
    bool assumption_broken = false;
    for (std::size_t j = 0; j < walkers.size(); ++j) {
      Walker& w = walkers[j];
      w.p += coconav::Vec2(in.ConsumeFloatingPointInRange<double>(-0.2, 0.2),
                           in.ConsumeFloatingPointInRange<double>(-0.2, 0.2));
      coconav::PedestrianObservation o{static_cast<coconav::TrackId>(j), w.p, w.radius_m};
      switch (in.ConsumeIntegralInRange<int>(0, 31)) {
        case 0:
          continue;  // occluded this cycle
        case 1:
          w.p = coconav::Vec2(input.state(0) + mostly_in(in, -8.0, 8.0),
                              input.state(1) + mostly_in(in, -8.0, 8.0));
          o.position = w.p;
          assumption_broken = true;
          break;
        case 2:
          w.radius_m = mostly_in(in, 0.0, 0.6);
          o.radius_m = w.radius_m;
          assumption_broken = true;
          break;
        case 3:
          // NaN or inf (rejected, B), or a finite value: a one-frame jump of the observation,
          // outside the speed bound of Theorem 1.
          o.position.x() = any_double(in);
          assumption_broken = true;
          break;
        case 4:
          peds.push_back(o);  // duplicate entry
          o.position += coconav::Vec2(0.5, 0.0);
          break;
        default:
          break;
      }
      if (!w.p.allFinite() || !std::isfinite(w.radius_m) || w.radius_m < 0.0) {
        w = Walker{coconav::Vec2(input.state(0) + 5.0, input.state(1)), 0.25};
        assumption_broken = true;
      }
      peds.push_back(o);
    }
    if (in.ConsumeIntegralInRange<int>(0, 7) == 0) cycle_input.pedestrians = nullptr;
    if (in.ConsumeIntegralInRange<int>(0, 7) == 0) {
      obstacles.discs.assign(1, {coconav::Vec2(mostly_in(in, -5.0, 5.0), mostly_in(in, -5.0, 5.0)),
                                 mostly_in(in, 0.0, 1.0)});
      cycle_input.obstacles = &obstacles;
    }
    if (in.ConsumeIntegralInRange<int>(0, 15) == 0)
      cycle_input.reference.goal = coconav::Vec2(any_double(in), any_double(in));

    const Planner::Report& r = planner->step(cycle_input);
    ++cycles;
#ifdef COCONAV_FUZZ_VERBOSE
    std::fprintf(stderr,
                 "k=%lld mode=%s margin=%g q1eff=%g q1raw=%g robot=(%g,%g) sel1=(%g,%g) e=%d B=%d "
                 "V=%d N=%d faults=%d tracked=%d\n",
                 static_cast<long long>(r.k), coconav::to_string(r.mode), r.selected.margin,
                 r.q_eff[0], r.q_raw[0], cycle_input.state(0), cycle_input.state(1),
                 planner->selected_rollout().positions[1].x(),
                 planner->selected_rollout().positions[1].y(), r.miss_one_step ? 1 : 0,
                 r.perception_exception ? 1 : 0, r.violation ? 1 : 0, r.no_certified_action ? 1 : 0,
                 r.faults.any() ? 1 : 0, r.tracked);
    for (int j = 0; j < planner->forecast().size(); ++j)
      std::fprintf(stderr, "   forecast id %lld tau1 (%g,%g) r %g\n",
                   static_cast<long long>(planner->forecast().id(j)),
                   planner->forecast().at(j, 1).x(), planner->forecast().at(j, 1).y(),
                   planner->forecast().radius(j));
    for (const auto& o : peds)
      std::fprintf(stderr, "   obs id %lld (%g,%g) r %g\n", static_cast<long long>(o.id),
                   o.position.x(), o.position.y(), o.radius_m);
#endif
    COCONAV_FUZZ_CHECK(!(r.mode == coconav::Mode::kNominal && !r.selected.certified));
    COCONAV_FUZZ_CHECK(r.command.allFinite());
    COCONAV_FUZZ_CHECK(r.no_certified_action == !r.selected.certified);
    COCONAV_FUZZ_CHECK(r.q_eff != nullptr && r.q_raw != nullptr);
    for (int tau = 0; tau < pc.horizon; ++tau) {
      COCONAV_FUZZ_CHECK(!std::isnan(r.q_eff[tau]) && r.q_eff[tau] >= 0.0);
      COCONAV_FUZZ_CHECK(!std::isnan(r.q_raw[tau]));
    }
    if (r.faults.time_rejected || r.faults.state_non_finite) {
      COCONAV_FUZZ_CHECK(r.mode == coconav::Mode::kBraking && r.no_certified_action);
      COCONAV_FUZZ_CHECK(r.perception_exception);
    }
    if (r.faults.observations_rejected > 0) COCONAV_FUZZ_CHECK(r.mode != coconav::Mode::kNominal);
    // The pathwise inequality as recorded (V_k <= e_k + B_k + N_{k-1}). It holds whenever the
    // robot follows the planner's model; a tampered state at k-1 or k breaks that assumption
    // (the planner planned from, or judged V at, a state the robot was not in).
    const bool model_followed = !tampered && !previous_tampered && previous_followed;
    double largest_body_m = 0.0;
    for (const Walker& w : walkers) largest_body_m = std::max(largest_body_m, w.radius_m);
    const bool radius_condition =
        pc.relevance_radius_m >= reach_without_body + largest_body_m &&
        std::min(pc.exception_radius_m, pc.relevance_radius_m) >=
            exception_reach_without_body + largest_body_m;  // false if any is NaN
    const bool assumptions =
        radius_condition && previous_radius_condition && !assumption_broken && !previous_broken;
    if (r.k > 0 && model_followed && assumptions) {
      const int rhs =
          (r.miss_one_step ? 1 : 0) + (r.perception_exception ? 1 : 0) + (previous_n ? 1 : 0);
      if ((r.violation ? 1 : 0) > rhs) {
        std::fprintf(stderr,
                     "pathwise: k=%lld V=1 e=0 B=0 N_prev=0 relevance=%g exception=%g d_safe=%g "
                     "peds=%d faults=%d mode_prev=%s\n",
                     static_cast<long long>(r.k), pc.relevance_radius_m, pc.exception_radius_m,
                     pc.certifier.d_safe_m,
                     cycle_input.pedestrians ? static_cast<int>(peds.size()) : -1,
                     r.faults.any() ? 1 : 0, coconav::to_string(previous_mode));
        for (const auto& o : peds) {
          std::fprintf(stderr, "  id %lld at distance %g radius %g\n", static_cast<long long>(o.id),
                       (o.position - cycle_input.state.head<2>()).norm(), o.radius_m);
        }
      }
      COCONAV_FUZZ_CHECK((r.violation ? 1 : 0) <= rhs);
    }
    previous_n = r.no_certified_action;
    previous_mode = r.mode;
    // The robot follows its model from the true state (untampered) with the command.
    Eigen::Matrix<double, 5, 1> next;
    robot->step(input.state.data(), r.command.data(), next.data());
    previous_followed = next.allFinite();
    if (previous_followed) input.state = next;
    previous_tampered = tampered;
    previous_broken = assumption_broken;
    previous_radius_condition = radius_condition;
  }
  const coconav::LedgerReport rep = planner->ledger().report();
  COCONAV_FUZZ_CHECK(rep.nominal + rep.contingency + rep.braking == rep.steps);
  COCONAV_FUZZ_CHECK(rep.steps == (cycles > 0 ? cycles - 1 : 0));
  return 0;
}
