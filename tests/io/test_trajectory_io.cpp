// Trajectory output of runs and configuration import (issue 7).
#include <gtest/gtest.h>

#include "../support/support.hpp"
#include "shields/io/state_file.hpp"
#include "shields/io/trajectory_output.hpp"
#include "shields/trajectory/lammps_data.hpp"

namespace fs = std::filesystem;
using namespace shields;

TEST(TrajectoryIo, ExportedAndReimportedConfigurationGivesTheSameForces) {
  const Model m = test::model_with({"system.n=120", "system.width=12", "model.theta=0.3"});
  Simulation sim(m, random_placement(m));
  for (int k = 0; k < 30000; ++k) sim.step();  // landed: a bed with contacts
  const fs::path file = test::fresh_dir("export") += ".data";
  trajectory::write_lammps_data(file, io::make_frame(sim, false));
  io::LoadedState loaded = io::load_start_state(file.string(), m.size_ratio);
  Simulation again(m, loaded.state);
  const auto a = io::make_frame(sim, true), b = io::make_frame(again, true);
  ASSERT_EQ(a.id, b.id);
  ASSERT_GT(sim.observables().contacts, 20);
  for (std::size_t i = 0; i < a.id.size(); ++i) {
    EXPECT_EQ(a.x[i], b.x[i]);
    EXPECT_NEAR(a.fx[i], b.fx[i], 1e-9 * (1 + std::abs(a.fx[i])));
    EXPECT_NEAR(a.fy[i], b.fy[i], 1e-9 * (1 + std::abs(a.fy[i])));
    EXPECT_NEAR(a.phi[i], b.phi[i], 1e-14);
  }
}

TEST(TrajectoryIo, H5mdPositionsReadByH5pyEqualTheFinalState) {
  const fs::path cfg = fs::temp_directory_path() / "shields_traj.toml";
  test::write_text(cfg, "[system]\nn = 60\nwidth = 10.0\n[model]\ntheta = 0.3\n[run]\nt_max = 2.0\n"
                        "[output]\ntrajectory_interval = 0.5\ntrajectory_format = \"h5md\"\n");
  const fs::path out = test::fresh_dir("traj");
  ASSERT_EQ(test::shields_cli("run " + cfg.string() + " --quiet --out " + out.string()), 0);
  const fs::path script = fs::temp_directory_path() / "shields_h5check.py";
  test::write_text(script,
                   "import sys, h5py, numpy as np\n"
                   "f = h5py.File(sys.argv[1], 'r')\n"
                   "pos = f['particles/all/position/value'][-1]\n"
                   "rows = [l for l in open(sys.argv[2]) if not l.startswith('#')][1:]\n"
                   "xy = np.array([[float(v) for v in r.split(',')[3:5]] for r in rows])\n"
                   "print(len(f['particles/all/position/step']))\n"
                   "sys.exit(0 if np.array_equal(pos[:, :2], xy) else 1)\n");
  const std::string cmd = std::string(SHIELDS_PYTHON) + " " + script.string() + " " +
                          (out / "trajectory.h5").string() + " " +
                          (out / "final_state.csv").string() + " > " +
                          (out / "frames.txt").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_GE(std::stoi(test::read_text(out / "frames.txt")), 5);  // t = 0, 0.5, ..., final
}

TEST(TrajectoryIo, ResumedRunContinuesTheTrajectoryFile) {
  const fs::path cfg = fs::temp_directory_path() / "shields_traj_resume.toml";
  test::write_text(cfg, "[system]\nn = 60\nwidth = 10.0\n[model]\ntheta = 0.3\n[run]\nt_max = 3.0\n"
                        "[output]\ntrajectory_interval = 0.25\ntrajectory_format = \"lammps\"\n");
  const fs::path whole = test::fresh_dir("traj_whole"), parts = test::fresh_dir("traj_parts");
  ASSERT_EQ(test::shields_cli("run " + cfg.string() + " --quiet --out " + whole.string()), 0);
  ASSERT_EQ(test::shields_cli("run " + cfg.string() + " --quiet --stop-at-step 1500 --out " +
                              parts.string()),
            3);
  ASSERT_EQ(test::shields_cli("run --quiet --resume " + parts.string()), 0);
  EXPECT_EQ(test::read_text(whole / "trajectory.dump"), test::read_text(parts / "trajectory.dump"));
}
