// Fluid profiles and drag laws (kernels/fluid*.hpp, kernels/drag*.hpp) against their closed forms,
// and the registries that name them.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "shields/kernels/drag.hpp"
#include "shields/kernels/fluid.hpp"

using namespace shields::kernels;

namespace {

// Parameters by name, as ParamSet::real gives them to a law's constructor.
struct FakeParams {
  double b = 4, in_bed = 0.2, phi = 0.55, width = 0.04, reynolds = 7, ratio = 1.4, hindrance = 0;
  double real(std::string_view n) const {
    if (n == "model.b") return b;
    if (n == "model.step_in_bed") return in_bed;
    if (n == "model.step_phi") return phi;
    if (n == "model.step_width") return width;
    if (n == "model.drag_reynolds") return reynolds;
    if (n == "system.size_ratio") return ratio;
    if (n == "model.drag_hindrance") return hindrance;
    throw std::logic_error("no parameter " + std::string(n));
  }
};

TEST(FluidProfile, Exponential) {
  const ExponentialProfile f(4.0);
  EXPECT_DOUBLE_EQ(f(0.5), 1.0);
  EXPECT_DOUBLE_EQ(f(0.8), std::exp(-4.0 * 0.3));
  EXPECT_FALSE(ExponentialProfile(0.0).needs_phi());
  EXPECT_TRUE(ExponentialProfile(2.0).needs_phi());
}

TEST(FluidProfile, SmoothStepAgainstLogisticForm) {
  const FakeParams p;
  const SmoothStepProfile f(p);
  // (1 - tanh x) / 2 = 1 / (1 + e^{2x}): the same step written independently.
  for (double phi = 0.0; phi <= 0.9; phi += 0.01) {
    const double want = p.in_bed + (1 - p.in_bed) / (1 + std::exp(2 * (phi - p.phi) / p.width));
    EXPECT_NEAR(f(phi), want, 1e-15) << phi;
  }
  EXPECT_NEAR(f(p.phi), (1 + p.in_bed) / 2, 1e-15);
  EXPECT_NEAR(f(0.0), 1.0, 1e-10);       // above the bed: the free stream
  EXPECT_NEAR(f(0.85), p.in_bed, 1e-6);   // deep in the bed
  for (double phi = 0.0; phi < 0.9; phi += 0.01) EXPECT_GE(f(phi), f(phi + 0.01));
  EXPECT_TRUE(f.needs_phi());
  EXPECT_FALSE(SmoothStepProfile(1.0, 0.5, 0.1).needs_phi());
}

TEST(DragLaw, LinearIsLinear) {
  const LinearDrag d;
  EXPECT_TRUE(LinearDrag::linear);
  EXPECT_EQ(d.factor(0, 123.0), 1.0);
  EXPECT_EQ(d.factor(1, 0.0), 1.0);
}

TEST(DragLaw, DallavalleAgainstDragCoefficient) {
  const FakeParams p;
  const DallavalleDrag d(p);
  EXPECT_FALSE(DallavalleDrag::linear);
  // F = (π/8) ρ D² C_D |w| w with C_D = (0.63 + 4.8/sqrt(Re))², Re = |w| D / ν, relative to its
  // Re -> 0 limit (π/8) ρ ν D 4.8² w: factor = C_D Re / 4.8².
  for (int s = 0; s < 2; ++s)
    for (double w : {1e-6, 0.01, 0.3, 1.0, 4.0, 30.0}) {
      const double D = s ? p.ratio : 1.0, Re = p.reynolds * w * D;
      const double cd = std::pow(0.63 + 4.8 / std::sqrt(Re), 2);
      EXPECT_NEAR(d.factor(s, w * w), cd * Re / (4.8 * 4.8), 1e-13 * cd * Re) << s << " " << w;
      EXPECT_NEAR(d.reynolds(s, w * w), Re, 1e-14 * Re);
    }
  EXPECT_EQ(d.factor(0, 0.0), 1.0);  // the linear law at Re = 0
  EXPECT_NEAR(DallavalleDrag(1.0, 1.0).factor(0, 1.0), std::pow(0.63 + 4.8, 2) / 23.04, 1e-15);
}

TEST(LawRegistry, NamesAndMakeByName) {
  EXPECT_EQ(FluidProfiles::names(),
            (std::vector<std::string>{"exponential", "smooth_step", "mixing_length"}));
  EXPECT_EQ(DragLaws::names(), (std::vector<std::string>{"linear", "dallavalle"}));
  const FakeParams p;
  const FluidProfile f = FluidProfiles::make("smooth_step", p);
  EXPECT_TRUE(std::holds_alternative<SmoothStepProfile>(f));
  EXPECT_EQ(FluidProfiles::name_of(f), "smooth_step");
  EXPECT_TRUE(std::holds_alternative<DallavalleDrag>(DragLaws::make("dallavalle", p)));
  EXPECT_THROW(FluidProfiles::make("exp", p), std::invalid_argument);
  EXPECT_THROW(DragLaws::make("", p), std::invalid_argument);
}

}  // namespace
