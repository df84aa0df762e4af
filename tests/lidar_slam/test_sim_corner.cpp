// Regression: the open-sky corner (431, -9) of urban-canyon-long, where the odometry lost
// track (0.3 m -> 14 m error in 5 s). Sweeps there have so few returns on the top HDL-32E
// beam (+10.67 deg, open sky) that the 99.5th elevation percentile fell one beam low and the
// sensor guess flipped to a 64-ring uniform model: no ground found, 90 planar features instead
// of 560, scan-to-scan registration without matches. Runs $P3_BIN_DIR/p3_sim (25 s, .bin
// sweeps: no ring field, no time) into a temporary folder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "p3/lidar/io.h"
#include "p3/lidar/odometry.h"
#include "sim_run.h"

namespace p3::lidar {
namespace {

namespace fs = std::filesystem;

TEST(SimCorner, OpenSkyCornerKeepsTrack) {
  std::string error;
  const fs::path dir =
      test::RunSimScenario("tests/lidar_slam/scenarios/urban-canyon-long-corner.yaml", "sim_corner",
                           "--format bin", &error);
  ASSERT_FALSE(dir.empty()) << error;
  const auto truth = ReadTumPoses((dir / "truth/lidar.tum").string());
  const auto files = ListScanFiles((dir / "lidar").string());
  ASSERT_EQ(files.size(), truth.size());
  ASSERT_GT(files.size(), 200u);
  LidarOdometry odom;
  int wrong_rings = 0, no_ground = 0;
  double max_err = 0, end_err = 0;
  // The map frame is the first LiDAR frame: truth heading at the start is south (-y).
  const Eigen::Matrix3d R0 = truth[0].linear();
  for (size_t k = 0; k < files.size(); ++k) {
    LidarScan scan = ReadScanFile(files[k]);
    scan.stamp = core::GpsTime::FromSeconds(k * 0.1);
    scan.scan_period_s = 0.1;
    const OdometryResult r = odom.Process(scan);
    ASSERT_TRUE(r.pose_valid) << k << " " << ToString(r.status) << " " << r.message;
    if (r.counters.rings != 32) ++wrong_rings;
    if (r.counters.ground_points < 10000) ++no_ground;
    // Error after aligning the first pose (rigid: the estimate is in the first LiDAR frame).
    const Eigen::Vector3d p = R0 * r.T_map_lidar.translation() + truth[0].translation();
    end_err = (p - truth[k].translation()).norm();
    max_err = std::max(max_err, end_err);
  }
  std::printf(
      "corner: %zu scans, %d with a ring count != 32, %d with < 10000 ground points; "
      "error max %.3f m, end %.3f m\n",
      files.size(), wrong_rings, no_ground, max_err, end_err);
  EXPECT_EQ(wrong_rings, 0);
  EXPECT_EQ(no_ground, 0);
  EXPECT_LT(max_err, 1.0);  // 220 m driven; before the fix 29 m at the end
  fs::remove_all(dir);
}

}  // namespace
}  // namespace p3::lidar
