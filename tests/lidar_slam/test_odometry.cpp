// Odometry on ray-cast 32-beam sweeps of a synthetic street (drift, deskew, covariance growth)
// and bad input (empty, NaN/inf, repeated or backward stamps, one ring).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "p3/lidar/covariance.h"
#include "p3/lidar/odometry.h"
#include "p3/lidar/preprocess.h"
#include "sim_scene.h"

namespace p3::lidar {
namespace {

const core::GpsTime kT0 = core::GpsTime::FromWeekTow(2050, 46800.0);

// Vehicle path: 8 m/s along x with a slow yaw and a small lateral weave; sensor 1.8 m up.
Eigen::Isometry3d TruthWorld(double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(-20 + 8.0 * t, 0.5 * std::sin(0.4 * t), 1.8);
  T.linear() = Eigen::AngleAxisd(0.04 * t + 0.02 * std::sin(0.4 * t), Eigen::Vector3d::UnitZ())
                   .toRotationMatrix();
  return T;
}

struct DriveRun {
  std::vector<OdometryResult> out;
  std::vector<Eigen::Isometry3d> truth;  // T_map_lidar (map = first LiDAR frame)
};

DriveRun Drive(int scans, bool deskew, bool moving_sweep, int map_every_scans = 1) {
  const test::Scene scene = test::StreetScene();
  test::SpinLidar lidar;
  lidar.noise = PolarNoise{0.02, 0.3e-3, 0.3e-3};
  LidarParams p;
  p.deskew = deskew;
  p.map_every_scans = map_every_scans;
  LidarOdometry odom(p);
  std::mt19937 rng(5);
  DriveRun r;
  for (int k = 0; k < scans; ++k) {
    const double tk = 0.1 * k;
    auto pose = [&](double tau) { return TruthWorld(moving_sweep ? tk + tau : tk); };
    r.out.push_back(odom.Process(test::CastScan(scene, lidar, pose, kT0 + tk, &rng)));
    r.truth.push_back(TruthWorld(0).inverse() * TruthWorld(tk));
  }
  return r;
}

double Drift(const DriveRun& r) {
  double dist = 0;
  for (size_t k = 1; k < r.truth.size(); ++k)
    dist += (r.truth[k].translation() - r.truth[k - 1].translation()).norm();
  return (r.out.back().T_map_lidar.translation() - r.truth.back().translation()).norm() / dist;
}

TEST(SyntheticOdometry, DriftDeskewAndCovariance) {
  const DriveRun r = Drive(30, true, true);
  for (size_t k = 0; k < r.out.size(); ++k) {
    const OdometryResult& o = r.out[k];
    ASSERT_TRUE(o.pose_valid) << k << " " << ToString(o.status) << " " << o.message;
    EXPECT_EQ(o.status, k == 0 ? ScanStatus::kInitialized : ScanStatus::kOk) << k;
    EXPECT_EQ(o.stamp, kT0 + 0.1 * double(k));  // exact stamps, no rounding
    if (k > 0) {
      EXPECT_EQ(o.prev_stamp, kT0 + 0.1 * double(k - 1));
      // Relative pose agrees with the composition of the absolute ones.
      const Eigen::Isometry3d rel = r.out[k - 1].T_map_lidar.inverse() * o.T_map_lidar;
      EXPECT_LT(PoseError(rel, o.T_prev_cur).norm(), 1e-9);
      EXPECT_LT(PoseError(o.T_prev_cur, r.truth[k - 1].inverse() * r.truth[k]).head<3>().norm(),
                0.05)
          << k;
    }
    // Well-formed covariances: symmetric positive definite, growing along the drive.
    for (const Matrix6d* c :
         {&o.cov_map_lidar, &o.cov_prev_cur, &o.cov_prev_cur_svd, &o.cov_prev_cur_hessian}) {
      EXPECT_LT((*c - c->transpose()).norm(), 1e-15);
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix6d>(*c).eigenvalues()(0), 0.0);
    }
    if (k > 0) {
      EXPECT_GT(o.cov_map_lidar.trace(), r.out[k - 1].cov_map_lidar.trace());
    }
  }
  EXPECT_EQ(r.out[0].T_map_lidar.matrix(), Eigen::Matrix4d::Identity());
  const double drift = Drift(r);
  std::printf("synthetic 32-beam street, 24 m: drift %.3f %% of distance\n", 100 * drift);
  EXPECT_LT(drift, 0.01);
}

TEST(SyntheticOdometry, MappingEveryThirdScan) {
  // LeGO-LOAM's mapping interval: scan-to-map (and keyframes) on scans 3, 6, ... only; the
  // pose follows the odometry in between and the drift stays small.
  const DriveRun r = Drive(30, true, true, 3);
  int mapped = 0;
  for (size_t k = 1; k < r.out.size(); ++k) {
    const OdometryResult& o = r.out[k];
    ASSERT_TRUE(o.pose_valid) << k << " " << ToString(o.status) << " " << o.message;
    const bool map_scan = k % 3 == 0;
    mapped += o.counters.map_iterations > 0;
    EXPECT_EQ(o.counters.map_iterations > 0, map_scan) << k;
    if (!map_scan) {
      EXPECT_FALSE(o.is_keyframe) << k;
    }
  }
  EXPECT_EQ(mapped, 9);
  const double drift = Drift(r);
  std::printf("synthetic street, mapping every 3rd scan: drift %.3f %%\n", 100 * drift);
  EXPECT_LT(drift, 0.01);
}

TEST(SyntheticOdometry, DeskewHelpsWhenTheSweepMoves) {
  const double with = Drift(Drive(20, true, true));
  const double without = Drift(Drive(20, false, true));
  std::printf("drift with deskew %.3f %%, without %.3f %%\n", 100 * with, 100 * without);
  EXPECT_LT(with, without);
}

LidarScan GoodScan(core::GpsTime stamp, double x) {
  test::SpinLidar lidar;
  lidar.azimuth_steps = 900;
  std::mt19937 rng(3);
  return test::CastScan(
      test::StreetScene(), lidar, [&](double) { return TruthWorld(x / 8.0); }, stamp, &rng);
}

// A 32-ring sweep without per-point times, in firing order (every column fires the rings in
// turn), spinning clockwise from azimuth 0, whose rings 24-31 (open sky above the horizon) see
// something only at 40-45% and 80-95% of the sweep: their times must still be the firing
// times. Timed from each ring's own first return they were 0.04 s early, and the last sector
// became a period early (-0.01 s instead of 0.09 s: the deskew then moves those returns by a
// whole sweep's motion, 1.2 m at 12 m/s).
LidarScan FiringOrderSweepWithGaps(double period_s, int cols) {
  LidarScan scan;
  scan.scan_period_s = period_s;
  for (int c = 0; c < cols; ++c) {
    const double frac = (c + 0.5) / cols, az = -2 * M_PI * frac;  // clockwise from 0
    for (int r = 0; r < 32; ++r) {
      const bool sky = r >= 24 && !((frac > 0.40 && frac < 0.45) || (frac > 0.80 && frac < 0.95));
      if (sky) continue;
      const double el = (-30.67 + 1.3333 * r) * M_PI / 180, range = 12.0 + 3 * std::sin(5 * az);
      PointXYZIRT q;
      q.x = static_cast<float>(range * std::cos(el) * std::cos(az));
      q.y = static_cast<float>(range * std::cos(el) * std::sin(az));
      q.z = static_cast<float>(range * std::sin(el));
      scan.points.push_back(q);
    }
  }
  return scan;
}

TEST(AzimuthTime, FiringOrderRingsWithGapsKeepTheirFiringTimes) {
  const double period = 0.1;
  const LidarScan scan = FiringOrderSweepWithGaps(period, 1800);
  LidarParams p;
  ScanCounters c;
  const RangeImage img = ProjectScan(scan, p, &c);
  ASSERT_EQ(img.rows, 32);
  int tested = 0, upper = 0;
  double worst_s = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int col = 0; col < img.cols; ++col) {
      const int k = img.idx(r, col);
      if (img.range[k] < 0) continue;
      const double az = std::atan2(img.xyz[k].y(), img.xyz[k].x());
      double frac = -az / (2 * M_PI);
      if (frac < 0) frac += 1;
      worst_s = std::max(worst_s, std::fabs(img.time_s[k] - frac * period));
      ++tested;
      upper += r >= 24;
    }
  EXPECT_GT(tested, 40000);
  EXPECT_GT(upper, 2000);
  EXPECT_LT(worst_s, 1e-4);  // a column is 5.6e-5 s
}

TEST(BadInput, ClearStatusAndNoCrash) {
  LidarOdometry odom;
  LidarScan empty;
  empty.stamp = kT0;
  OdometryResult r = odom.Process(empty);
  EXPECT_EQ(r.status, ScanStatus::kEmptyCloud);
  EXPECT_FALSE(r.pose_valid);

  LidarScan nan = GoodScan(kT0, 0);
  for (auto& p : nan.points) p.x = std::numeric_limits<float>::quiet_NaN();
  r = odom.Process(nan);
  EXPECT_EQ(r.status, ScanStatus::kTooFewPoints);
  EXPECT_EQ(r.counters.nonfinite_points, nan.points.size());
  EXPECT_NE(r.message.find("NaN"), std::string::npos) << r.message;

  LidarScan one_ring = GoodScan(kT0, 0);
  for (auto& p : one_ring.points) p.ring = 7;
  EXPECT_EQ(odom.Process(one_ring).status, ScanStatus::kSingleRing);
  LidarScan flat = GoodScan(kT0, 0);  // no ring field, all returns at one elevation
  flat.has_ring = false;
  for (auto& p : flat.points) p.z = 0;
  EXPECT_EQ(odom.Process(flat).status, ScanStatus::kSingleRing);

  // A good scan with 10% NaN/inf returns is used; the bad returns are counted.
  LidarScan mixed = GoodScan(kT0, 0);
  size_t bad = 0;
  for (size_t i = 0; i < mixed.points.size(); i += 10, ++bad)
    mixed.points[i].y =
        (i % 20) ? std::numeric_limits<float>::infinity() : std::numeric_limits<float>::quiet_NaN();
  r = odom.Process(mixed);
  EXPECT_EQ(r.status, ScanStatus::kInitialized);
  EXPECT_EQ(r.counters.nonfinite_points, bad);

  r = odom.Process(GoodScan(kT0, 0.8));
  EXPECT_EQ(r.status, ScanStatus::kRepeatedTimestamp);
  EXPECT_FALSE(r.pose_valid);
  r = odom.Process(GoodScan(kT0 + (-0.1), 0.8));
  EXPECT_EQ(r.status, ScanStatus::kTimeWentBackwards);
  r = odom.Process(GoodScan(kT0 + 0.1, 0.8));  // recovers: next good scan registers
  EXPECT_EQ(r.status, ScanStatus::kOk) << r.message;
  EXPECT_NEAR(r.T_prev_cur.translation().norm(), 0.8, 0.05);
  EXPECT_EQ(r.prev_stamp, kT0);

  std::map<std::string, uint64_t> c;
  for (const auto& [k, v] : odom.Counters()) c[k] = v;
  EXPECT_EQ(c["scans_received"], 8u);
  EXPECT_EQ(c["status_single_ring"], 2u);
  EXPECT_EQ(c["status_repeated_timestamp"], 1u);
  EXPECT_EQ(c["status_empty_cloud"], 1u);
}

}  // namespace
}  // namespace p3::lidar
