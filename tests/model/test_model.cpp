// model/model.cpp: the quantities the Model derives from the parameters, against their closed
// forms (docs/model.md §2, §4, §5). The size ratio is the parameter table's default, not a literal.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "../kernels/lens_table_check.hpp"
#include "../support/model_support.hpp"
#include "shields/base/error.hpp"
#include "shields/model/model.hpp"

using namespace shields;
using shields::test::default_size_ratio;
using shields::test::model_with;

TEST(Model, CollisionTimeAndTimeStepFollowTheStiffness) {
  for (double k : {1000.0, 5000.0, 20000.0}) {
    const Model m = model_with({"model.stiffness=" + std::to_string(k), "run.dt_fraction=0.02"});
    // t_c = π sqrt(m_s D_s / (2K)) with m_s = D_s = 1 (docs/model.md §5).
    EXPECT_DOUBLE_EQ(m.collision_time, std::numbers::pi / std::sqrt(2.0 * k));
    EXPECT_DOUBLE_EQ(m.dt, 0.02 * m.collision_time);
  }
}

TEST(Model, SpeciesOfTheSmallReference) {
  const double r = default_size_ratio();
  const Model m = model_with({"model.gamma=0.3", "model.theta=0.2"});
  EXPECT_EQ(m.size_ratio, r);
  EXPECT_DOUBLE_EQ(m.d_ref, 1.0);
  EXPECT_DOUBLE_EQ(m.m_ref, 1.0);
  EXPECT_DOUBLE_EQ(m.drag_ref, 0.3);  // B = Γ m sqrt(g'/D)
  const Species& s = m.species[small_species];
  const Species& l = m.species[large_species];
  EXPECT_DOUBLE_EQ(s.diameter, 1.0);
  EXPECT_DOUBLE_EQ(l.diameter, r);
  EXPECT_DOUBLE_EQ(l.mass, r * r);       // m_i = m (D_i/D)^2
  EXPECT_DOUBLE_EQ(l.drag, 0.3 * r);     // B_i = B (D_i/D)
  EXPECT_DOUBLE_EQ(l.drag_rate, 0.3 / r);
  EXPECT_DOUBLE_EQ(s.drag_rate, 0.3);
  // φ circle: R_i = D_i/2 + D_l (docs/model.md §4).
  EXPECT_DOUBLE_EQ(s.phi_radius, 0.5 + r);
  EXPECT_DOUBLE_EQ(l.phi_radius, 1.5 * r);
  EXPECT_DOUBLE_EQ(l.phi_area, std::numbers::pi * 2.25 * r * r);
  // v0 = Θ m g' / B.
  EXPECT_DOUBLE_EQ(m.v0, 0.2 / 0.3);
  EXPECT_DOUBLE_EQ(m.phi_range(small_species, large_species), 0.5 * (1.0 + r) + r);
  EXPECT_DOUBLE_EQ(m.min_width(), 2.0 * r + m.skin);
}

TEST(Model, TheMeanReferenceUsesTheNumberMeanDiameter) {
  const double r = default_size_ratio();
  // 7 grains, half large: round(3.5) = 4 large, 3 small.
  const Model m = model_with({"system.n=7", "model.reference_diameter=mean", "model.gamma=0.5"});
  EXPECT_EQ(m.n_large, 4);
  const double d = (3.0 + 4.0 * r) / 7.0;
  EXPECT_DOUBLE_EQ(m.d_ref, d);
  EXPECT_DOUBLE_EQ(m.m_ref, d * d);
  EXPECT_DOUBLE_EQ(m.drag_ref, 0.5 * d * d / std::sqrt(d));
  EXPECT_DOUBLE_EQ(m.species[small_species].mass, 1.0);  // masses stay m_s (D_i/D_s)^2
  EXPECT_DOUBLE_EQ(m.species[large_species].mass, r * r);
  EXPECT_DOUBLE_EQ(m.species[small_species].drag, m.drag_ref / d);
}

TEST(Model, ReynoldsNumberAndSetTheta) {
  Model m = model_with({"model.theta=0.3", "model.gamma=0.2", "model.rep_factor=2"});
  EXPECT_DOUBLE_EQ(m.reynolds(), 2.0 * 0.3 / (0.2 * 0.2));  // Re_p = rep_factor Θ / Γ²
  EXPECT_DOUBLE_EQ(Model::particle_reynolds(1.0, 0.5, 0.5), 2.0);
  m.set_theta(0.6);
  EXPECT_DOUBLE_EQ(m.theta, 0.6);
  EXPECT_DOUBLE_EQ(m.v0, 0.6 / 0.2);
  EXPECT_DOUBLE_EQ(m.reynolds(), 2.0 * 0.6 / (0.2 * 0.2));
}

TEST(Model, ThresholdsAndTheSurfaceLayerComeFromTheParameters) {
  const Model d = model_with({});
  EXPECT_EQ(d.a_thresh, 0.1);     // docs/protocols.md §6.3
  EXPECT_EQ(d.v_thresh, 0.01);
  EXPECT_EQ(d.surface_bin, 1.0);  // docs/model.md §5: bins of height D_s
  const Model m =
      model_with({"model.a_thresh=0.2", "model.v_thresh=inf", "model.surface_bin=0.5"});
  EXPECT_EQ(m.a_thresh, 0.2);
  EXPECT_TRUE(std::isinf(m.v_thresh));
  EXPECT_EQ(m.surface_bin, 0.5);
}

TEST(Model, NoFluidNeedsNoShieldsNumberAndNoGrainMayReachItsOwnImage) {
  const Model still = model_with({"model.gamma=0", "model.theta=0"});
  EXPECT_EQ(still.v0, 0.0);
  EXPECT_THROW(model_with({"model.gamma=0", "model.theta=0.1"}), Error);
  const double r = default_size_ratio();
  const double min_w = 2.0 * r + 0.3;  // the φ range of two large grains plus the skin
  EXPECT_NO_THROW(model_with({"system.width=3.125"}));  // the study's narrowest bed
  EXPECT_NO_THROW(model_with({"system.width=" + std::to_string(min_w + 1e-6)}));
  try {
    model_with({"system.width=" + std::to_string(min_w - 1e-3)});
    ADD_FAILURE() << "a width below 2 size_ratio + skin was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("system.width"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("own periodic image"), std::string::npos) << e.what();
  }
}

// The lens tables at the model's own size ratio (system.size_ratio's default; the spread of ratios:
// tests/kernels/test_lens_table.cpp).
TEST(LensTable, MatchesClosedFormAtTheModelsSizeRatio) {
  shields::kernels::test::expect_tables_match_closed_form(shields::test::default_size_ratio());
}

namespace {
// Pair laws the registry does not hold (kernels/pair_laws.hpp): one that gives torques, one that
// does not.
struct TwistLaw {
  static constexpr std::string_view name = "twist";
  static constexpr unsigned provides =
      shields::kernels::kForce | shields::kernels::kTorque | shields::kernels::kBranch;
};
struct PullLaw {
  static constexpr std::string_view name = "pull";
  static constexpr unsigned provides = shields::kernels::kForce | shields::kernels::kBranch;
};
}  // namespace

// Torques exist only where the grains rotate (with friction): a law that gives them is refused
// without, naming it; the registry's laws give none.
TEST(Model, APairLawWithTorquesIsRefusedWithoutRotation) {
  std::tuple<std::optional<TwistLaw>, std::optional<PullLaw>> laws;
  EXPECT_NO_THROW(require_rotation_for_torques(laws, false));
  std::get<1>(laws).emplace();
  EXPECT_NO_THROW(require_rotation_for_torques(laws, false));
  std::get<0>(laws).emplace();
  try {
    require_rotation_for_torques(laws, false);
    ADD_FAILURE() << "a torque law without rotation was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'twist' gives torques"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(require_rotation_for_torques(laws, true));
  EXPECT_NO_THROW(model_with({"model.cohesion=0.5", "model.cohesion_range=0.2"}));
}
