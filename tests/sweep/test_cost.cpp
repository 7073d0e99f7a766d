// The cost estimate against hand-computed numbers: particle-steps from N, Δt and the protocol's
// time, core-seconds from the static and mobile rates, wall time on P cores with chains.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>

#include <gtest/gtest.h>

#include "helpers.hpp"
#include "shields/base/error.hpp"
#include "shields/sweep/cost.hpp"
#include "shields/sweep/plan.hpp"

using namespace shields;
using namespace shields::sweep;

namespace {

using sweep_test::parse;

// Δt = dt_fraction x t_c, t_c = π sqrt(1 / (2 K)) (docs/model.md; model.cpp).
double dt_of(double stiffness, double dt_fraction) {
  return dt_fraction * std::numbers::pi * std::sqrt(1.0 / (2.0 * stiffness));
}

const Throughput kRates{2.0e6, 1.0e6, "test"};

}  // namespace

TEST(SweepCost, ProtocolAIsNTimesTmaxOverDtAtTheMobileRate) {
  const auto runs = expand_plan(parse("[system]\nn = 50\nwidth = 10.0\n[model]\nstiffness = 2000.0\n"
                                      "[run]\nprotocol = \"A\"\nt_max = 30.0\ndt_fraction = 0.05\n"));
  const RunCost c = estimate_run(runs[0].config, kRates);
  const double steps = std::ceil(30.0 / dt_of(2000.0, 0.05));
  EXPECT_DOUBLE_EQ(c.steps, steps);
  EXPECT_DOUBLE_EQ(c.particle_steps, 50 * steps);
  EXPECT_DOUBLE_EQ(c.core_seconds, 50 * steps / 1.0e6);
  EXPECT_DOUBLE_EQ(c.mobile_time, 30.0);
  EXPECT_DOUBLE_EQ(c.static_time, 0.0);
}

TEST(SweepCost, ABedSettlingAtThetaZeroIsCostedToItsRecordedSettlingTimeNotToTmax) {
  // max(60, 20 / Γ) τ_s (docs/sweep.md, Costs), never beyond t_max.
  auto mobile_time = [](const char* gamma, const char* t_max) {
    const auto runs = expand_plan(parse(std::string("[model]\ntheta = 0.0\ngamma = ") + gamma +
                                        "\n[run]\nprotocol = \"A\"\nt_max = " + t_max + "\n"));
    return estimate_run(runs[0].config, kRates).mobile_time;
  };
  EXPECT_DOUBLE_EQ(mobile_time("0.1", "1000.0"), 200.0);
  EXPECT_DOUBLE_EQ(mobile_time("0.25", "1000.0"), 80.0);
  EXPECT_DOUBLE_EQ(mobile_time("1.0", "1000.0"), 60.0);
  EXPECT_DOUBLE_EQ(mobile_time("0.1", "150.0"), 150.0);
  // Θ > 0 keeps the bound t_max: whether the bed stops is what the run finds out.
  const auto runs = expand_plan(parse("[model]\ntheta = 0.3\ngamma = 0.1\n[run]\nprotocol = \"A\"\n"
                                      "t_max = 1000.0\n"));
  EXPECT_DOUBLE_EQ(estimate_run(runs[0].config, kRates).mobile_time, 1000.0);
}

TEST(SweepCost, ProtocolBRampsAtTheStaticRateAndRelaxesAndHoldsAtTheMobileRate) {
  const auto runs = expand_plan(parse(
      "[system]\nn = 40\nwidth = 10.0\n[run]\nprotocol = \"B\"\ntheta_start = 0.1\n"
      "theta_max = 1.0\nramp_fraction = 0.1\ncheck_window = 2.0\nt_hold_max = 7.0\nt_max = 500.0\n"));
  const RunCost c = estimate_run(runs[0].config, kRates);
  const double dt = dt_of(runs[0].config.real("model.stiffness"), runs[0].config.real("run.dt_fraction"));
  const double t_c = dt / runs[0].config.real("run.dt_fraction");
  // Θ = 0.1 x 1.1^k reaches 1.0 after ceil(ln 10 / ln 1.1) = 25 levels of 2 t_c each.
  const double levels = std::ceil(std::log(10.0) / std::log(1.1));
  ASSERT_EQ(levels, 25.0);
  EXPECT_NEAR(c.static_time, levels * 2.0 * t_c, 1e-12);
  // 75 τ_s of rearranging per e-fold of Θ (ln 10 of them), then the hold; capped by t_max = 500.
  const double t_mobile = std::log(10.0) * 75.0 + 7.0;
  ASSERT_LT(c.static_time + t_mobile, 500.0);
  EXPECT_DOUBLE_EQ(c.mobile_time, t_mobile);
  const double s_static = std::ceil(c.static_time / dt), s_mobile = std::ceil(t_mobile / dt);
  // (Δt here and in the model may differ in the last bit: a step either way from the ceiling.)
  EXPECT_NEAR(c.particle_steps, 40 * (s_static + s_mobile), 40 * 2);
  EXPECT_NEAR(c.core_seconds, 40 * s_static / 2.0e6 + 40 * s_mobile / 1.0e6, 40 * 2 / 1.0e6);
  // t_max caps the early verdict's hold; without it the failing hold lasts the horizon t_max
  // (permanence on protocol A's clock, after the failure as an A run); theta_start = 0 with Θ = 0
  // is never raised: one check window at rest.
  const auto capped = expand_plan(parse(
      "[run]\nprotocol = \"B\"\ntheta_start = 0.1\ntheta_max = 1.0\nt_hold_max = 700.0\n"
      "t_max = 100.0\n"));
  const RunCost cc = estimate_run(capped[0].config, kRates);
  EXPECT_NEAR(cc.mobile_time, std::log(10.0) * 75.0 + 100.0, 1e-9);
  const auto horizon = expand_plan(parse(
      "[run]\nprotocol = \"B\"\ntheta_start = 0.1\ntheta_max = 1.0\nt_max = 2000.0\n"));
  EXPECT_NEAR(estimate_run(horizon[0].config, kRates).mobile_time, std::log(10.0) * 75.0 + 2000.0,
              1e-9);
  const auto flat =
      expand_plan(parse("[model]\ntheta = 0.0\n[run]\nprotocol = \"B\"\nt_max = 20.0\n"));
  const RunCost fc = estimate_run(flat[0].config, kRates);
  EXPECT_NEAR(fc.static_time, flat[0].config.real("run.check_window") * t_c, 1e-12);
  EXPECT_DOUBLE_EQ(fc.mobile_time, 0.0);
  // With rest tested over blocks of 1.5 τ_s (model.rest_window), each level lasts a block.
  const auto blocks = expand_plan(parse(
      "[system]\nn = 40\nwidth = 10.0\n[model]\nrest_window = 1.5\n[run]\nprotocol = \"B\"\n"
      "theta_start = 0.1\ntheta_max = 1.0\nramp_fraction = 0.1\nt_max = 500.0\n"));
  EXPECT_NEAR(estimate_run(blocks[0].config, kRates).static_time, levels * 1.5, 1e-12);
}

TEST(SweepCost, AToleranceForPhiScalesEachRateByItsRecordedFactor) {
  const std::string b_run =
      "[system]\nn = 40\nwidth = 10.0\n[run]\nprotocol = \"B\"\ntheta_start = 0.1\n"
      "theta_max = 1.0\nt_hold_max = 7.0\nt_max = 500.0\n";
  const RunCost exact = estimate_run(expand_plan(parse(b_run))[0].config, kRates);
  const RunCost tol =
      estimate_run(expand_plan(parse(b_run + "[model]\nphi_tolerance = 0.001\n"))[0].config, kRates);
  EXPECT_DOUBLE_EQ(tol.particle_steps, exact.particle_steps);
  const double n_static = 40 * std::ceil(exact.static_time / dt_of(5000.0, 1.0 / 40.0));
  const double static_s = n_static / kRates.static_rate;
  const double mobile_s = exact.core_seconds - static_s;
  EXPECT_NEAR(tol.core_seconds,
              static_s / kRates.tolerant_static_factor + mobile_s / kRates.tolerant_mobile_factor,
              1e-9 * exact.core_seconds);
  // b = 0 needs no φ: the tolerance changes nothing.
  const RunCost flat = estimate_run(
      expand_plan(parse(b_run + "[model]\nb = 0.0\nphi_tolerance = 0.001\n"))[0].config, kRates);
  const RunCost flat_exact =
      estimate_run(expand_plan(parse(b_run + "[model]\nb = 0.0\n"))[0].config, kRates);
  EXPECT_DOUBLE_EQ(flat.core_seconds, flat_exact.core_seconds);
}

TEST(SweepCost, PlanTotalsChainsAndWallOnPCores) {
  const Plan plan = parse(sweep_test::twelve_run_plan());
  const auto runs = expand_plan(plan);
  const PlanCost p = estimate_plan("twelve", runs, kRates);
  double total = 0;
  std::map<std::pair<std::uint64_t, int>, double> chains;  // (point, replica) -> core-seconds
  for (const auto& r : runs) {
    const double s = estimate_run(r.config, kRates).core_seconds;
    total += s;
    chains[{r.point_hash, r.replica}] += s;
  }
  double longest = 0;
  for (const auto& [key, s] : chains) longest = std::max(longest, s);
  EXPECT_EQ(p.runs, 12u);
  EXPECT_NEAR(p.core_seconds, total, 1e-9 * total);
  EXPECT_NEAR(p.longest_chain_seconds, longest, 1e-9 * longest);
  EXPECT_NEAR(wall_seconds_on(p, 2), total / 2, 1e-9 * total);
  EXPECT_NEAR(wall_seconds_on(p, 1000), longest, 1e-9 * longest);  // the chain is the floor
  const std::string text = format_costs({p, p}, kRates, {2, 1000});
  EXPECT_NE(text.find("wall on 1000 cores (h)"), std::string::npos) << text;
  EXPECT_NE(text.find("total"), std::string::npos) << text;
  EXPECT_NE(text.find("test"), std::string::npos) << text;  // the rates' source is printed
}

TEST(SweepCost, RatesAreParsedOrRefused) {
  const Throughput t = parse_throughput("1.5e7,9e6");
  EXPECT_DOUBLE_EQ(t.static_rate, 1.5e7);
  EXPECT_DOUBLE_EQ(t.mobile_rate, 9e6);
  for (const char* bad : {"1e7", "1e7,", "a,b", "1e7,-3", "0,1", "1e7,2e6x", "inf,1"})
    EXPECT_THROW(parse_throughput(bad), Error) << bad;
  sweep_test::TempDir dir("cost");
  sweep_test::write_file(dir / "bench.json",
                         R"({"cases": [{"name": "full_static", "particle_steps_per_cpu_second": 3e6},
                                       {"name": "full_mobile", "particle_steps_per_cpu_second": 2e6},
                                       {"name": "contact_only", "particle_steps_per_cpu_second": 9e9}]})");
  const Throughput b = throughput_from_bench_json((dir / "bench.json").string());
  EXPECT_DOUBLE_EQ(b.static_rate, 3e6);
  EXPECT_DOUBLE_EQ(b.mobile_rate, 2e6);
  // The developed mobile bed, where the file has it, is the mobile rate (the runs that never stop).
  sweep_test::write_file(dir / "developed.json",
                         R"({"cases": [{"name": "mobile_developed", "particle_steps_per_cpu_second": 1.5e6},
                                       {"name": "full_static", "particle_steps_per_cpu_second": 3e6},
                                       {"name": "full_mobile", "particle_steps_per_cpu_second": 2e6}]})");
  EXPECT_DOUBLE_EQ(throughput_from_bench_json((dir / "developed.json").string()).mobile_rate, 1.5e6);
  // The tolerance's factors from the *_phi_tol cases' speedup_vs_exact, where the run has them.
  sweep_test::write_file(dir / "tolerant.json",
                         R"({"cases": [{"name": "full_static", "particle_steps_per_cpu_second": 3e6},
                                       {"name": "full_mobile", "particle_steps_per_cpu_second": 2e6},
                                       {"name": "ramp_static_phi_tol", "particle_steps_per_cpu_second": 6e6, "speedup_vs_exact": 1.9},
                                       {"name": "mobile_developed_phi_tol", "particle_steps_per_cpu_second": 2e6, "speedup_vs_exact": 1.1}]})");
  const Throughput tol = throughput_from_bench_json((dir / "tolerant.json").string());
  EXPECT_DOUBLE_EQ(tol.tolerant_static_factor, 1.9);
  EXPECT_DOUBLE_EQ(tol.tolerant_mobile_factor, 1.1);
  EXPECT_DOUBLE_EQ(b.tolerant_static_factor, Throughput{}.tolerant_static_factor);  // recorded
  sweep_test::write_file(dir / "partial.json", R"({"cases": [{"name": "full_static", "particle_steps_per_cpu_second": 3e6}]})");
  EXPECT_THROW(throughput_from_bench_json((dir / "partial.json").string()), Error);
  EXPECT_THROW(throughput_from_bench_json((dir / "missing.json").string()), Error);
  const Throughput r = recorded_throughput();
  EXPECT_GT(r.static_rate, 0);
  EXPECT_GT(r.mobile_rate, 0);
}
