// SPDX-License-Identifier: MIT
// Every configuration error reachable from PlannerConfig (and the stage configs the planner
// builds from it) throws coconav::ConfigError naming the field as "Struct::member", both from
// validate() and from the constructor that consumes the config.
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "coconav/models/double_integrator.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"

namespace coconav {
namespace planner_config_test {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The field named by the ConfigError `f` throws, or "<none>" / "<other exception>".
std::string thrown_field(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    // The message starts with the field, so a user reading only what() sees it too.
    if (std::string(e.what()).rfind(e.field(), 0) != 0) return "<field not in message>";
    return e.field();
  } catch (...) {
    return "<other exception>";
  }
  return "<none>";
}

/// A planner built from `c` with the predictor sized like the planner.
void build_planner(const PlannerConfig& c) {
  const Unicycle robot{UnicycleConfig{}};
  const ConstantVelocityPredictor predictor(ConstantVelocityConfig{
      c.history_length > 0 ? c.history_length : 1, c.horizon > 0 ? c.horizon : 1});
  CoCoNavPlanner<Unicycle> planner(robot, predictor, c);
}

/// Applies `mutate` to a default PlannerConfig and expects validate() and the planner's
/// constructor to throw a ConfigError naming `field`.
void expect_planner_rejects(const std::function<void(PlannerConfig&)>& mutate,
                            const std::string& field) {
  PlannerConfig c;
  mutate(c);
  EXPECT_EQ(thrown_field([&] { c.validate(); }), field) << "validate()";
  EXPECT_EQ(thrown_field([&] { build_planner(c); }), field) << "constructor";
}

TEST(PlannerConfig, DefaultsAreValidAndBuild) {
  const PlannerConfig c;
  EXPECT_NO_THROW(c.validate());
  EXPECT_NO_THROW(build_planner(c));
}

TEST(PlannerConfig, RejectsBadTopLevelFields) {
  expect_planner_rejects([](PlannerConfig& c) { c.horizon = 0; }, "PlannerConfig::horizon");
  expect_planner_rejects([](PlannerConfig& c) { c.horizon = -3; }, "PlannerConfig::horizon");
  expect_planner_rejects([](PlannerConfig& c) { c.max_pedestrians = 0; },
                         "PlannerConfig::max_pedestrians");
  expect_planner_rejects([](PlannerConfig& c) { c.history_length = 0; },
                         "PlannerConfig::history_length");
  for (const double bad : {0.0, -1.0, kNan}) {
    expect_planner_rejects([bad](PlannerConfig& c) { c.deadline_s = bad; },
                           "PlannerConfig::deadline_s");
  }
  for (const double bad : {-0.1, kNan, kInf}) {
    expect_planner_rejects([bad](PlannerConfig& c) { c.initial_radius_rate_mps = bad; },
                           "PlannerConfig::initial_radius_rate_mps");
  }
  for (const double bad : {0.0, -2.0, kNan}) {
    expect_planner_rejects([bad](PlannerConfig& c) { c.relevance_radius_m = bad; },
                           "PlannerConfig::relevance_radius_m");
  }
  for (const double bad : {0.0, -2.0, kNan}) {
    expect_planner_rejects([bad](PlannerConfig& c) { c.exception_radius_m = bad; },
                           "PlannerConfig::exception_radius_m");
  }
  expect_planner_rejects([](PlannerConfig& c) { c.score = static_cast<JointScore>(7); },
                         "PlannerConfig::score");
}

TEST(PlannerConfig, ReachRadiiFollowTheRadiusConditions) {
  // The evaluation: d_safe 0.1 m, R_r 0.35 m, walkers of 0.25 m up to 1.3 x 1.8 m/s, a 1 m/s
  // robot, dt = 0.2 s, constant-velocity forecasts (docs/guarantees.md, "Relevance").
  const CertifierConfig cert;
  ReachAssumptions a;
  a.pedestrian_speed_max_mps = 2.34;
  EXPECT_NEAR(minimum_relevance_radius_m(cert, a), 0.1 + 0.35 + 0.25 + 3.34 * 0.2, 1e-12);
  EXPECT_NEAR(minimum_exception_radius_m(cert, a), 0.1 + 0.35 + 0.25 + 3.34 * 0.2 + 0.468, 1e-12);
  // The defaults cover their documented ranges: 3.5 m/s walkers at dt = 0.2 s, 1.75 m/s at
  // dt = 0.4 s.
  const PlannerConfig defaults;
  a.pedestrian_speed_max_mps = 3.5;
  EXPECT_LE(minimum_exception_radius_m(cert, a), defaults.exception_radius_m);
  EXPECT_LE(minimum_relevance_radius_m(cert, a), defaults.relevance_radius_m);
  a.dt_s = 0.4;
  a.pedestrian_speed_max_mps = 1.75;
  EXPECT_LE(minimum_exception_radius_m(cert, a), defaults.exception_radius_m + 1e-12);
  a.pedestrian_speed_max_mps = 2.0;
  EXPECT_GT(minimum_exception_radius_m(cert, a), defaults.exception_radius_m);
  // An explicit forecast bound replaces v_ped dt.
  a.forecast_step_max_m = 0.0;
  EXPECT_NEAR(minimum_exception_radius_m(cert, a), minimum_relevance_radius_m(cert, a), 1e-12);
  // Bad assumptions name their field.
  const auto field_of = [&](const std::function<void(ReachAssumptions&)>& spoil) {
    ReachAssumptions bad;
    spoil(bad);
    try {
      (void)minimum_exception_radius_m(cert, bad);
    } catch (const ConfigError& e) {
      return std::string(e.field());
    }
    return std::string("no error");
  };
  EXPECT_EQ(field_of([](ReachAssumptions& r) { r.dt_s = 0.0; }), "ReachAssumptions::dt_s");
  EXPECT_EQ(field_of([](ReachAssumptions& r) { r.robot_speed_max_mps = -1.0; }),
            "ReachAssumptions::robot_speed_max_mps");
  EXPECT_EQ(field_of([](ReachAssumptions& r) { r.pedestrian_speed_max_mps = kInf; }),
            "ReachAssumptions::pedestrian_speed_max_mps");
  EXPECT_EQ(field_of([](ReachAssumptions& r) { r.pedestrian_radius_max_m = kNan; }),
            "ReachAssumptions::pedestrian_radius_max_m");
  EXPECT_EQ(field_of([](ReachAssumptions& r) { r.forecast_step_max_m = -0.1; }),
            "ReachAssumptions::forecast_step_max_m");
  CertifierConfig bad_cert;
  bad_cert.d_safe_m = -1.0;
  EXPECT_THROW((void)minimum_relevance_radius_m(bad_cert, ReachAssumptions{}), ConfigError);
}

TEST(PlannerConfig, AcceptsDocumentedInfinities) {
  PlannerConfig c;
  c.deadline_s = kInf;          // no deadline
  c.relevance_radius_m = kInf;  // every pedestrian is relevant
  c.exception_radius_m = kInf;  // B within the relevance radius
  c.mpc.time_budget_s = kInf;   // no solver budget
  EXPECT_NO_THROW(c.validate());
  EXPECT_NO_THROW(build_planner(c));
}

TEST(PlannerConfig, RejectsBadCalibratorFields) {
  using C = PlannerConfig;
  for (const double bad : {0.0, 1.0, -0.5, 1.5, kNan}) {
    expect_planner_rejects([bad](C& c) { c.calibrator.cpi.alpha = bad; }, "CpiConfig::alpha");
  }
  for (const double bad : {-1.0, kNan, kInf}) {
    expect_planner_rejects([bad](C& c) { c.calibrator.cpi.learning_rate = bad; },
                           "CpiConfig::learning_rate");
    expect_planner_rejects([bad](C& c) { c.calibrator.cpi.k_i = bad; }, "CpiConfig::k_i");
  }
  expect_planner_rejects([](C& c) { c.calibrator.cpi.lr_window = 0; }, "CpiConfig::lr_window");
  for (const double bad : {0.0, -1.0, kNan, kInf}) {
    expect_planner_rejects([bad](C& c) { c.calibrator.cpi.c_sat = bad; }, "CpiConfig::c_sat");
  }
  // initial_threshold is overwritten per horizon by the planner when initial_radius_rate_mps
  // > 0; with the prior switched off the user's value is used and must be finite.
  for (const double bad : {kNan, kInf}) {
    expect_planner_rejects(
        [bad](C& c) {
          c.initial_radius_rate_mps = 0.0;
          c.calibrator.cpi.initial_threshold = bad;
        },
        "CpiConfig::initial_threshold");
  }

  expect_planner_rejects(
      [](C& c) {
        c.calibrator.method = CalibratorMethod::kQuantileTracker;
        c.calibrator.quantile_tracker.alpha = 0.0;
      },
      "QuantileTrackerConfig::alpha");
  expect_planner_rejects(
      [](C& c) {
        c.calibrator.method = CalibratorMethod::kQuantileTracker;
        c.calibrator.quantile_tracker.lr_window = 0;
      },
      "QuantileTrackerConfig::lr_window");
  expect_planner_rejects(
      [](C& c) {
        c.calibrator.method = CalibratorMethod::kQuantileTracker;
        c.calibrator.quantile_tracker.learning_rate = kInf;
      },
      "QuantileTrackerConfig::learning_rate");

  const auto aci = [](C& c) { c.calibrator.method = CalibratorMethod::kAci; };
  expect_planner_rejects(
      [&](C& c) {
        aci(c);
        c.calibrator.aci.alpha = 1.0;
      },
      "AciConfig::alpha");
  expect_planner_rejects(
      [&](C& c) {
        aci(c);
        c.calibrator.aci.learning_rate = -0.1;
      },
      "AciConfig::learning_rate");
  expect_planner_rejects(
      [&](C& c) {
        aci(c);
        c.calibrator.aci.window_length = 0;
      },
      "AciConfig::window_length");
  expect_planner_rejects(
      [&](C& c) {
        aci(c);
        c.calibrator.aci.burnin = -1;
      },
      "AciConfig::burnin");
  expect_planner_rejects([](C& c) { c.calibrator.method = static_cast<CalibratorMethod>(9); },
                         "CalibratorConfig::method");
}

TEST(PlannerConfig, UnselectedCalibratorIsNotValidated) {
  // Only the selected method is used, so only it is checked (documented in CalibratorConfig).
  PlannerConfig c;
  c.calibrator.aci.window_length = 0;
  EXPECT_NO_THROW(c.validate());
}

TEST(PlannerConfig, RejectsBadCertifierFields) {
  using C = PlannerConfig;
  for (const double bad : {-0.01, kNan, kInf}) {
    expect_planner_rejects([bad](C& c) { c.certifier.robot_radius_m = bad; },
                           "CertifierConfig::robot_radius_m");
    expect_planner_rejects([bad](C& c) { c.certifier.d_safe_m = bad; },
                           "CertifierConfig::d_safe_m");
    expect_planner_rejects([bad](C& c) { c.certifier.epsilon_m = bad; },
                           "CertifierConfig::epsilon_m");
    expect_planner_rejects([bad](C& c) { c.certifier.obstacle_margin_m = bad; },
                           "CertifierConfig::obstacle_margin_m");
  }
}

TEST(PlannerConfig, RejectsBadContingencyFields) {
  using C = PlannerConfig;
  for (const double bad : {0.0, 1.0, -0.5, kNan}) {
    expect_planner_rejects(
        [bad](C& c) {
          c.contingency.slow_scales = {0.5, bad};
        },
        "ContingencyConfig::slow_scales");
  }
  for (const double bad : {-1.0, kNan, kInf}) {
    expect_planner_rejects([bad](C& c) { c.contingency.turn_rate_radps = bad; },
                           "ContingencyConfig::turn_rate_radps");
    expect_planner_rejects([bad](C& c) { c.contingency.w_speed = bad; },
                           "ContingencyConfig::w_speed");
    expect_planner_rejects([bad](C& c) { c.contingency.w_smooth = bad; },
                           "ContingencyConfig::w_smooth");
  }
}

TEST(PlannerConfig, RejectsBadMpcFields) {
  using C = PlannerConfig;
  // Sizes: the kTiny backend has fixed-size normal equations up to H = 32; the planner copies
  // its horizon into the MPC, so a long planner horizon is a size mismatch with the backend.
  expect_planner_rejects([](C& c) { c.horizon = 40; }, "SoftMpcConfig::horizon");
  {
    PlannerConfig c;
    c.horizon = 40;
    c.mpc.backend = MpcBackend::kProblem;
    EXPECT_NO_THROW(c.validate());
  }
  expect_planner_rejects([](C& c) { c.mpc.max_pedestrians = -1; },
                         "SoftMpcConfig::max_pedestrians");
  expect_planner_rejects([](C& c) { c.mpc.max_discs = -1; }, "SoftMpcConfig::max_discs");
  expect_planner_rejects([](C& c) { c.mpc.max_segments = -1; }, "SoftMpcConfig::max_segments");
  expect_planner_rejects([](C& c) { c.mpc.max_iterations = 0; }, "SoftMpcConfig::max_iterations");
  for (const double bad : {-0.1, kNan, kInf}) {
    expect_planner_rejects([bad](C& c) { c.mpc.margin_buffer_m = bad; },
                           "SoftMpcConfig::margin_buffer_m");
    expect_planner_rejects([bad](C& c) { c.mpc.obstacle_margin_m = bad; },
                           "SoftMpcConfig::obstacle_margin_m");
    expect_planner_rejects([bad](C& c) { c.mpc.function_tolerance = bad; },
                           "SoftMpcConfig::function_tolerance");
    expect_planner_rejects([bad](C& c) { c.mpc.gradient_tolerance = bad; },
                           "SoftMpcConfig::gradient_tolerance");
    expect_planner_rejects([bad](C& c) { c.mpc.parameter_tolerance = bad; },
                           "SoftMpcConfig::parameter_tolerance");
  }
  for (const double bad : {0.0, -0.1, kNan, kInf}) {
    expect_planner_rejects([bad](C& c) { c.mpc.penalty_softness_m = bad; },
                           "SoftMpcConfig::penalty_softness_m");
    expect_planner_rejects([bad](C& c) { c.mpc.q_cap_m = bad; }, "SoftMpcConfig::q_cap_m");
    expect_planner_rejects([bad](C& c) { c.mpc.goal_slowdown_radius_m = bad; },
                           "SoftMpcConfig::goal_slowdown_radius_m");
  }
  for (const double bad : {0.0, -1.0, kNan}) {
    expect_planner_rejects([bad](C& c) { c.mpc.time_budget_s = bad; },
                           "SoftMpcConfig::time_budget_s");
  }
  expect_planner_rejects([](C& c) { c.mpc.backend = static_cast<MpcBackend>(5); },
                         "SoftMpcConfig::backend");
}

TEST(PlannerConfig, RejectsBadMpcWeights) {
  using C = PlannerConfig;
  const std::vector<std::pair<double MpcWeights::*, std::string>> fields = {
      {&MpcWeights::goal_tracking, "MpcWeights::goal_tracking"},
      {&MpcWeights::terminal, "MpcWeights::terminal"},
      {&MpcWeights::speed, "MpcWeights::speed"},
      {&MpcWeights::control_effort, "MpcWeights::control_effort"},
      {&MpcWeights::smoothness, "MpcWeights::smoothness"},
      {&MpcWeights::saturation, "MpcWeights::saturation"},
      {&MpcWeights::pedestrian, "MpcWeights::pedestrian"},
      {&MpcWeights::obstacle, "MpcWeights::obstacle"}};
  for (const auto& [member, name] : fields) {
    for (const double bad : {-1.0, kNan, kInf}) {
      expect_planner_rejects([m = member, bad](C& c) { c.mpc.weights.*m = bad; }, name);
    }
  }
}

TEST(PlannerConfig, RejectsPredictorWithAnotherHorizon) {
  // A constant-velocity predictor of H = 12 inside a planner of H = 8 would fail every cycle
  // (and brake forever): caught at construction.
  PlannerConfig c;
  c.horizon = 8;
  const Unicycle robot{UnicycleConfig{}};
  EXPECT_EQ(
      thrown_field([&] { CoCoNavPlanner<Unicycle> p(robot, ConstantVelocityPredictor{}, c); }),
      "PlannerConfig::horizon");
  EXPECT_EQ(thrown_field([&] {
              CoCoNavPlanner<Unicycle> p(robot, ConstantVelocityPredictor({8, 8}), c);
            }),
            "<none>");
}

TEST(StageConfigs, UnicycleConfigNamesEveryField) {
  const auto rejects = [](const std::function<void(UnicycleConfig&)>& mutate) {
    UnicycleConfig c;
    mutate(c);
    const std::string a = thrown_field([&] { c.validate(); });
    const std::string b = thrown_field([&] { Unicycle u(c); });
    EXPECT_EQ(a, b);
    return a;
  };
  for (const double bad : {0.0, -0.2, kNan, kInf}) {
    EXPECT_EQ(rejects([bad](UnicycleConfig& c) { c.dt_s = bad; }), "UnicycleConfig::dt_s");
    EXPECT_EQ(rejects([bad](UnicycleConfig& c) { c.omega_max_radps = bad; }),
              "UnicycleConfig::omega_max_radps");
    EXPECT_EQ(rejects([bad](UnicycleConfig& c) { c.a_max_mps2 = bad; }),
              "UnicycleConfig::a_max_mps2");
    EXPECT_EQ(rejects([bad](UnicycleConfig& c) { c.alpha_max_radps2 = bad; }),
              "UnicycleConfig::alpha_max_radps2");
  }
  EXPECT_EQ(rejects([](UnicycleConfig& c) { c.v_min_mps = kNan; }), "UnicycleConfig::v_min_mps");
  EXPECT_EQ(rejects([](UnicycleConfig& c) { c.v_min_mps = -kInf; }), "UnicycleConfig::v_min_mps");
  EXPECT_EQ(rejects([](UnicycleConfig& c) { c.v_max_mps = kInf; }), "UnicycleConfig::v_max_mps");
  // Mismatched limits: v_max below v_min.
  EXPECT_EQ(rejects([](UnicycleConfig& c) {
              c.v_min_mps = 0.5;
              c.v_max_mps = 0.4;
            }),
            "UnicycleConfig::v_max_mps");
}

TEST(StageConfigs, DoubleIntegratorConfigRejectsBadStep) {
  DoubleIntegratorConfig c;
  c.dt_s = 0.0;
  EXPECT_EQ(thrown_field([&] { c.validate(); }), "DoubleIntegratorConfig::dt_s");
  c = DoubleIntegratorConfig{};
  c.a_max_mps2 = kNan;
  EXPECT_EQ(thrown_field([&] { c.validate(); }), "DoubleIntegratorConfig::a_max_mps2");
}

TEST(StageConfigs, TrackHistoryArchiveLedgerAndPredictorConfigs) {
  EXPECT_EQ(thrown_field([] {
              TrackHistory t(TrackHistoryConfig{0, 64});
            }),
            "TrackHistoryConfig::history_length");
  EXPECT_EQ(thrown_field([] {
              TrackHistory t(TrackHistoryConfig{8, 0});
            }),
            "TrackHistoryConfig::max_tracks");

  const auto archive = [](const std::function<void(ArchiveConfig&)>& mutate) {
    ArchiveConfig c;
    mutate(c);
    return thrown_field([&] { ForecastArchive a(c); });
  };
  EXPECT_EQ(archive([](ArchiveConfig& c) { c.horizon = 0; }), "ArchiveConfig::horizon");
  EXPECT_EQ(archive([](ArchiveConfig& c) { c.max_tracks = 0; }), "ArchiveConfig::max_tracks");
  for (const double bad : {0.0, -1.0, kNan}) {
    EXPECT_EQ(archive([bad](ArchiveConfig& c) { c.relevance_radius_m = bad; }),
              "ArchiveConfig::relevance_radius_m");
  }
  EXPECT_EQ(archive([](ArchiveConfig& c) { c.score = static_cast<JointScore>(3); }),
            "ArchiveConfig::score");
  EXPECT_EQ(archive([](ArchiveConfig&) {}), "<none>");

  for (const double bad : {0.0, 1.0, kNan, kInf}) {
    EXPECT_EQ(thrown_field([bad] {
                SafetyLedger l(LedgerConfig{bad, 1.0});
              }),
              "LedgerConfig::delta");
  }
  EXPECT_EQ(thrown_field([] { SafetyLedger l(LedgerConfig{0.1, kNan}); }), "LedgerConfig::c_sat");
  EXPECT_EQ(thrown_field([] { SafetyLedger l(LedgerConfig{0.1, kInf}); }), "<none>");

  EXPECT_EQ(thrown_field([] {
              ConstantVelocityPredictor p({0, 12});
            }),
            "ConstantVelocityConfig::history_length");
  EXPECT_EQ(thrown_field([] {
              ConstantVelocityPredictor p({8, 0});
            }),
            "ConstantVelocityConfig::horizon");
}

TEST(StageConfigs, SizesOfStandAloneStages) {
  CalibratorConfig cal;
  EXPECT_EQ(thrown_field([&] { HorizonCalibrator h(0, cal); }), "HorizonCalibrator::horizon");
  EXPECT_EQ(thrown_field([] { HorizonCalibrator h(std::vector<CalibratorConfig>{}); }),
            "HorizonCalibrator::horizon");
  cal.cpi.lr_window = 0;
  EXPECT_EQ(thrown_field([&] { HorizonCalibrator h(4, cal); }), "CpiConfig::lr_window");
  EXPECT_EQ(thrown_field([&] { HorizonCalibrator h(std::vector<CalibratorConfig>{cal}); }),
            "CpiConfig::lr_window");

  const Unicycle robot{UnicycleConfig{}};
  EXPECT_EQ(thrown_field([&] { ContingencyLibrary<Unicycle> l(robot, ContingencyConfig{}, 0); }),
            "ContingencyLibrary::horizon");
  EXPECT_EQ(thrown_field([] { Forecast f(0, 4); }), "Forecast::horizon");
  EXPECT_EQ(thrown_field([] { Forecast f(4, -1); }), "Forecast::max_tracks");
  EXPECT_EQ(thrown_field([] {
              Rollout r;
              r.resize(0, 5, 2);
            }),
            "Rollout::horizon");
  SoftMpcConfig m;
  m.horizon = 0;
  EXPECT_EQ(thrown_field([&] { SoftMpc<Unicycle> s(robot, m); }), "SoftMpcConfig::horizon");
  CertifierConfig cc;
  cc.epsilon_m = -1.0;
  EXPECT_EQ(thrown_field([&] { Certifier c(cc); }), "CertifierConfig::epsilon_m");
}

}  // namespace
}  // namespace planner_config_test
}  // namespace coconav
