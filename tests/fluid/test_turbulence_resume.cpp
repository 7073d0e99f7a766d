// Runs with turbulent fluctuations through the CLI (docs/model.md "Turbulent fluctuations"): the
// checkpoint holds the eddies, and an interrupted run resumed twice writes the files of the
// uninterrupted run byte for byte, with the prescribed profiles and with the coupled fluid.
#include <gtest/gtest.h>

#include "../support/resume.hpp"
#include "../support/support.hpp"

using namespace shields;

TEST(TurbulenceResume, PrescribedProfileRunResumesBitForBit) {
  test::expect_resumes_bit_for_bit(
      test::config_file("turbulence", "prescribed",
                        "[system]\nn = 120\nwidth = 12.0\n[model]\ntheta = 0.5\n"
                        "[turbulence]\nfluctuations = \"random_walk\"\nintensity = 0.3\n"
                        "eddy_lifetime = 0.3\n[run]\nt_max = 8.0\n"
                        "[output]\nprofile_interval = 2.0\n"),
      "tu_prescribed", "eddies");
}

TEST(TurbulenceResume, CoupledFluidRunResumesBitForBit) {
  test::expect_resumes_bit_for_bit(
      test::config_file("turbulence", "coupled",
                        "[system]\nn = 120\nwidth = 12.0\n[model]\ntheta = 0.4\n"
                        "fluid_profile = \"mixing_length\"\n[fluid]\nheight = 40.0\n"
                        "update_interval = 13\n[turbulence]\nfluctuations = \"random_walk\"\n"
                        "[run]\nt_max = 8.0\n[output]\nprofile_interval = 2.0\n"),
      "tu_coupled", "eddies");
}
