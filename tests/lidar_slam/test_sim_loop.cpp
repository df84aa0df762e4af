// Loop closure on the simulator's urban-canyon-loop scenario (one 560 m loop, then 12 s along
// its first street again): loops are closed only on the revisit, and the end error stays small.
// Runs $P3_BIN_DIR/p3_sim (82 s of data) into a temporary folder.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "p3/lidar/covariance.h"
#include "p3/lidar/io.h"
#include "p3/lidar/odometry.h"
#include "sim_run.h"

namespace p3::lidar {
namespace {

namespace fs = std::filesystem;

TEST(SimLoop, LoopsCloseOnlyOnTheRevisit) {
  std::string error;
  const fs::path dir =
      test::RunSimScenario("tools/sim/scenarios/urban-canyon-loop.yaml", "sim_loop", "", &error);
  ASSERT_FALSE(dir.empty()) << error;
  const auto truth = ReadTumPoses((dir / "truth/lidar.tum").string());
  const auto files = ListScanFiles((dir / "lidar").string());
  ASSERT_EQ(files.size(), truth.size());
  LidarParams p;
  p.loop_closure = true;
  LidarOdometry odom(p);
  int first_loop = -1, loops = 0;
  double end_err = 0;
  for (size_t k = 0; k < files.size(); ++k) {
    LidarScan scan = ReadScanFile(files[k]);
    scan.stamp = core::GpsTime::FromSeconds(k * 0.1);
    scan.scan_period_s = 0.1;
    const OdometryResult r = odom.Process(scan);
    ASSERT_TRUE(r.pose_valid) << k;
    if (r.loop_closed) {
      ++loops;
      if (first_loop < 0) first_loop = static_cast<int>(k);
      EXPECT_LT(r.loop_correction_m, 0.5) << k;
    }
    end_err = (r.T_map_lidar.translation() - (truth[0].inverse() * truth[k]).translation()).norm();
  }
  std::printf("%d loops closed, first at scan %d; end error %.3f m\n", loops, first_loop, end_err);
  // The loop is 560 m at 8 m/s: the start is passed again at scan ~700.
  EXPECT_GE(first_loop, 650);
  EXPECT_GE(loops, 3);
  EXPECT_LT(end_err, 0.5);  // under 0.1% of the 656 m driven
  fs::remove_all(dir);
}

}  // namespace
}  // namespace p3::lidar
