// The coupled fluid in the engine (engine/fluid_coupling.cpp): the grains feel the column's u at
// their height, grains and fluid exchange opposite momentum, the budget, the parameters and the
// checkpoint.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "../support/resume.hpp"
#include "../support/support.hpp"
#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/kernels/drag_dallavalle.hpp"
#include "shields/base/error.hpp"
#include "shields/run/observers.hpp"
#include "shields/run/run_checkpoint.hpp"

namespace fs = std::filesystem;
using namespace shields;
using test::config_file;
using test::fresh_dir;
using test::read_text;
using test::shields_cli;

namespace {

Model coupled(std::initializer_list<std::string> extra) {
  ParamSet p = test::params_with({"system.n=160", "system.width=16", "model.theta=0.2",
                                  "model.fluid_profile=mixing_length", "fluid.height=80"});
  for (const auto& a : extra) p.set_from_assignment(a);
  return Model::from_params(p);
}

}  // namespace

TEST(FluidCoupling, FluidPropertiesFollowFromDensityRatioAndGalileo) {
  const Model m = coupled({"fluid.density_ratio=2.0", "fluid.galileo=40"});
  const double rho_g = 4.0 / std::numbers::pi;
  EXPECT_DOUBLE_EQ(m.fluid.density, rho_g / 2.0);
  EXPECT_DOUBLE_EQ(m.fluid.viscosity, std::sqrt(2.0) / 40.0);  // sqrt(s g' D³) / Ga
  EXPECT_DOUBLE_EQ(m.fluid.stress, 0.2 * rho_g);               // Θ ρ_g g' D
  // Stokes limit of the Dallavalle drag of a sphere: B_i / m_i = 17.28 ν / (s D_i²).
  for (const Species& sp : m.species)
    EXPECT_DOUBLE_EQ(sp.drag_rate, 17.28 * m.fluid.viscosity / (2.0 * sp.diameter * sp.diameter));
  // A sphere settling in the Stokes regime: v = (s - 1) g D² / (17.28 ν) = s g' D² / (17.28 ν).
  EXPECT_NEAR(1.0 / m.species[0].drag_rate, 2.0 / (17.28 * m.fluid.viscosity), 1e-12);
}

// Γ of the coupled fluid, as the analysis derives it from s and Ga (17.28 / (Ga √s)), against the
// drag rate of the reference grain computed from ν: Γ = (B/m)_ref / sqrt(g'/D), for either
// reference diameter.
TEST(FluidCoupling, GammaIsTheReferenceDragRate) {
  for (const char* reference : {"small", "mean"}) {
    const Model m = coupled({"fluid.density_ratio=2.65", "fluid.galileo=30",
                             std::string("model.reference_diameter=") + reference});
    const double rate_ref = 17.28 * m.fluid.viscosity / (2.65 * m.d_ref * m.d_ref);
    EXPECT_NEAR(m.gamma, rate_ref * std::sqrt(m.d_ref), 1e-14) << reference;
    EXPECT_DOUBLE_EQ(m.gamma, Model::coupled_gamma(2.65, 30.0)) << reference;
  }
}

TEST(FluidCoupling, ParametersAreRefusedWhereTheyContradictTheCoupledFluid) {
  EXPECT_THROW(coupled({"model.gamma=0.5"}), Error);
  EXPECT_THROW(coupled({"model.drag_law=dallavalle", "model.drag_reynolds=3"}), Error);
  EXPECT_THROW(coupled({"fluid.height=0.2"}), Error);  // 2 cells
  EXPECT_THROW(test::model_with({"model.drag_law=dallavalle", "model.drag_hindrance=3"}), Error);
  EXPECT_THROW(coupled({"model.drag_hindrance=3"}), Error);  // the linear law has no hindrance
  EXPECT_NO_THROW(coupled({"model.drag_law=dallavalle", "model.drag_hindrance=3"}));
  std::string err;
  const auto cfg =
      config_file("fluid", "refuse", "[model]\nfluid_profile = \"mixing_length\"\ngamma = 0.7\n");
  EXPECT_EQ(
      shields_cli("run " + cfg.string() + " --quiet --out " + fresh_dir("fl_ref").string(), &err),
      2);
  EXPECT_NE(err.find("model.gamma"), std::string::npos) << err;
  const auto ok = config_file("fluid", "ok", "[model]\nfluid_profile = \"mixing_length\"\n");
  EXPECT_EQ(shields_cli("run " + ok.string() + " --set fluid.update_interval=0 --quiet --out " +
                            fresh_dir("fl_ref2").string(),
                        &err),
            2);
  EXPECT_NE(err.find("fluid.update_interval"), std::string::npos) << err;
}

TEST(FluidCoupling, HindranceIsRichardsonZaki) {
  const kernels::DallavalleDrag d(1.0, 1.4, 3.0);
  EXPECT_DOUBLE_EQ(d.hindrance(0.5), 8.0);
  EXPECT_DOUBLE_EQ(d.hindrance(0.0), 1.0);
  EXPECT_DOUBLE_EQ(d.hindrance(0.99), std::pow(0.05, -3.0));  // 1 - φ kept >= 0.05
  EXPECT_EQ(kernels::DallavalleDrag(1.0, 1.4).hindrance(0.7), 1.0);
}

TEST(FluidCoupling, GrainsFeelTheColumnAndGiveItTheirDrag) {
  for (const char* drag : {"linear", "dallavalle"}) {
    const Model m = coupled({std::string("model.drag_law=") + drag, "fluid.update_interval=7"});
    Simulation sim(m, random_placement(m));
    for (int k = 0; k < 7 * 40; ++k) sim.step();  // ends on an update
    const FluidColumn* f = sim.fluid_column();
    ASSERT_NE(f, nullptr);
    const State& s = sim.state();
    for (std::size_t i = 0; i < s.size(); ++i)
      ASSERT_EQ(sim.fluid_velocity()[i], f->velocity(s.y[i])) << i;
    // At the update the column took from the grains exactly the drag they feel (the linear law;
    // the nonlinear factor is frozen at the slip before the solve).
    double drag_sum = 0;
    for (std::size_t i = 0; i < s.size(); ++i) drag_sum += sim.drag_force_x(i);
    if (std::string(drag) == "linear") {
      EXPECT_NEAR(f->grain_stress_above(0), drag_sum / s.width, 1e-12 * (1 + std::abs(drag_sum)));
    }
    // Momentum budget of the fluid at every height.
    for (std::size_t c = 0; c < f->params().cells; ++c)
      ASSERT_NEAR(f->fluid_stress(c) + f->grain_stress_above(c + 1), m.fluid.stress, 1e-10) << c;
    // Between updates the grains follow u at their current height.
    for (int k = 0; k < 3; ++k) sim.step();
    for (std::size_t i = 0; i < s.size(); ++i)
      ASSERT_EQ(sim.fluid_velocity()[i], f->velocity(s.y[i])) << i;
  }
}

TEST(FluidCoupling, StaticBedTakesTheStressAtItsSurface) {
  // A bed settled in the still fluid, then sheared well below threshold: the fluid stress is τ
  // above the bed, the grains take it within a few grain diameters of the surface, and u decays
  // there.
  const Model settle = coupled({"system.n=100", "system.width=12", "model.theta=0"});
  Simulation rest(settle, random_placement(settle));
  for (int k = 0; k < 400000 && !(k > 1000 && rest.at_rest()); ++k) rest.step();
  ASSERT_TRUE(rest.at_rest());
  Model m = coupled({"system.n=100", "system.width=12", "model.theta=0.01"});
  Simulation sim(m, rest.state());
  for (int k = 0; k < 4000; ++k) sim.step();
  const FluidColumn& f = *sim.fluid_column();
  const double tau = m.fluid.stress;
  const double y_surf = surface_height(sim);
  double y_top = 0;
  for (double y : sim.state().y) y_top = std::max(y_top, y);
  EXPECT_NEAR(f.fluid_stress_at(y_top + 1.0), tau, 1e-12 * tau);
  EXPECT_NEAR(f.grain_stress_at(y_surf - 4.0), tau, 0.02 * tau);
  EXPECT_LT(std::abs(f.fluid_stress_at(y_surf - 4.0)), 0.02 * tau);
  EXPECT_LT(std::abs(f.velocity(y_surf - 4.0)), 0.02 * f.velocity(y_surf + 1.0));
  EXPECT_TRUE(sim.observables().max_speed < 0.05) << sim.observables().max_speed;
}

TEST(FluidCoupling, ProtocolsAAndBRunWithTheCoupledFluid) {
  const auto cfg = config_file("fluid", "protA",
                               "[system]\nn = 100\nwidth = 12.0\n[model]\ntheta = 0.02\n"
                               "fluid_profile = \"mixing_length\"\n[fluid]\nheight = 40.0\n"
                               "[run]\nprotocol = \"A\"\nt_max = 300.0\n");
  const fs::path dir = fresh_dir("fl_protA");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + dir.string()), 0);
  const std::string summary = read_text(dir / "summary.json");
  EXPECT_NE(summary.find("\"stopped\""), std::string::npos) << summary;
  const std::string ts = read_text(dir / "timeseries.csv");
  EXPECT_EQ(ts.substr(0, ts.find('\n')),
            "t,theta,mean_vx,a_max,max_speed,kinetic_energy,contacts,surface_height,q,q_star");
  const std::string prof = read_text(dir / "profiles.csv");
  EXPECT_NE(prof.substr(0, prof.find('\n')).find(",fluid_u,fluid_stress,grain_stress,stress_xy"),
            std::string::npos);
  // Protocol B from that bed: Θ (so τ) is ramped until the bed fails or Θ reaches theta_max.
  const fs::path b = fresh_dir("fl_protB");
  ASSERT_EQ(shields_cli("run " + cfg.string() +
                        " --quiet --set run.protocol=B --set run.start_from=" + dir.string() +
                        " --set run.theta_start=0.02 --set run.ramp_fraction=0.3 " +
                        "--set run.t_hold_max=10 --set run.theta_max=1.5 --set run.t_max=200 " +
                        "--out " + b.string()),
            0);
  const std::string sb = read_text(b / "summary.json");
  EXPECT_NE(sb.find("\"failed\""), std::string::npos) << sb;
}

TEST(FluidCoupling, InterruptedRunResumesBitForBit) {
  const auto cfg = config_file("fluid", "resume",
                               "[system]\nn = 120\nwidth = 12.0\n[model]\ntheta = 0.4\n"
                               "fluid_profile = \"mixing_length\"\ndrag_law = \"dallavalle\"\n"
                               "drag_hindrance = 2.0\n[fluid]\nheight = 40.0\n"
                               "update_interval = 13\n[run]\nt_max = 10.0\n"
                               "[output]\nprofile_interval = 2.0\n");
  // The checkpoint of a coupled run holds its column.
  test::expect_resumes_bit_for_bit(cfg, "fl", "fluid");
}

TEST(FluidCoupling, ThreadedCoupledRunIsReproducibleAndMatchesOneThread) {
  const Model m = coupled({"system.n=4000", "system.width=250", "model.theta=0.5",
                           "model.drag_law=dallavalle", "fluid.update_interval=20"});
  const State start = random_placement(m);
  auto run = [&](int threads) {
    Simulation sim(m, start);
    sim.set_threads(threads);
    for (int k = 0; k < 300; ++k) sim.step();
    return sim;
  };
  const Simulation one = run(1), a = run(2), b = run(2);
  if (a.threads() < 2) GTEST_SKIP() << "built without OpenMP";
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().vx, b.state().vx);
  EXPECT_EQ(a.fluid_column()->face_velocity(), b.fluid_column()->face_velocity());
  // One thread adds the pair forces in another order: round-off differences only.
  ASSERT_EQ(one.state().id, a.state().id);
  for (std::size_t i = 0; i < a.state().size(); ++i)
    ASSERT_NEAR(one.state().vx[i], a.state().vx[i], 1e-8) << i;
  const auto& u1 = one.fluid_column()->face_velocity();
  const auto& u2 = a.fluid_column()->face_velocity();
  for (std::size_t k = 0; k < u1.size(); ++k)
    ASSERT_NEAR(u1[k], u2[k], 1e-8 * (1 + std::abs(u1[k])));
}

// With turbulent fluctuations the column takes −b_i (u + u'_x − v_x) from each grain at the
// update, from the u'_i of that moment; the grains then feel u'_i of the new column's shear, so
// the exchange is exact up to that refresh: with the linear law the grain-borne stress the column
// took and the drag the grains feel after the update agree to 0.2 % of τ (measured 0.02 %; a
// column blind to u' would miss Σ B_i u'_x,i / W, 13 % of τ here), and the fluid's momentum
// budget holds exactly (docs/model.md "Turbulent fluctuations").
TEST(FluidCoupling, FluctuatingDragIsTheColumnsUpToTheRefreshOfSigma) {
  const Model m = coupled({"fluid.update_interval=7", "turbulence.fluctuations=random_walk"});
  Simulation sim(m, random_placement(m));
  for (int k = 0; k < 7 * 40; ++k) sim.step();  // ends on an update
  const FluidColumn* f = sim.fluid_column();
  const State& s = sim.state();
  double drag_sum = 0, fluct = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    drag_sum += sim.drag_force_x(i);
    fluct += std::abs(sim.fluctuation_x()[i]);
  }
  ASSERT_GT(fluct, 0.0);
  EXPECT_NEAR(f->grain_stress_above(0), drag_sum / s.width, 2e-3 * m.fluid.stress);
  for (std::size_t c = 0; c < f->params().cells; ++c)
    ASSERT_NEAR(f->fluid_stress(c) + f->grain_stress_above(c + 1), m.fluid.stress, 1e-10) << c;
}
