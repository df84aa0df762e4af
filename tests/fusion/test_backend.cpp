// The fusion backend on synthetic runs with a known answer: T_map_enu and the lever arm are
// recovered (analytic and autodiff Jacobians), the sliding window agrees with the batch, the
// fused antenna beats GNSS alone and LiDAR alone, its covariance is consistent, and bad input
// is refused with a named counter without corrupting the state.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "synthetic.h"

namespace p3::fusion {
namespace {

using testing::MakeRun;
using testing::RunCausal;
using testing::ScoreAntenna;
using testing::SyntheticRun;
using testing::SyntheticSpec;

// White GNSS noise (the paper's r1 model) in both the run and the backend: the tightest
// known-answer checks.
SyntheticSpec WhiteSpec() {
  SyntheticSpec s;
  s.gnss_bias_share = 0;
  return s;
}

FusionConfig WhiteConfig(const SyntheticRun& run);

FusionConfig Config(const SyntheticRun& run) {
  FusionConfig c;
  c.enu_origin = run.origin;
  c.lever_arm_sigma_m = 1.0;
  c.gnss_sigma_floor_m = 0;
  c.lidar_drift_m_per_m = 0;  // the synthetic LiDAR noise is exactly its stated covariance
  c.lidar_drift_rad_per_m = 0;
  c.track.map_referenced = false;  // its steps' errors are independent (a random walk)
  return c;
}

FusionConfig WhiteConfig(const SyntheticRun& run) {
  FusionConfig c = Config(run);
  c.gnss_bias_share = 0;
  return c;
}

double YawError(const Pose& a, const Pose& b) { return LogSO3(a.q * b.q.conjugate()).norm(); }

void ExpectRecovered(const SyntheticRun& run, FusionEstimator* est) {
  const std::vector<EpochEstimate> s = est->Smoothed();
  ASSERT_FALSE(s.empty());
  const EpochEstimate& e = s.back();
  // T_map_enu: within 3 sigma of its reported covariance, and 0.5 deg in yaw, 0.75 m
  // horizontally and 1.5 m vertically (the vertical lever arm trades with t_N^M's height:
  // only the prior separates them) absolutely; the lever arm within 3 sigma and 0.3 m
  // horizontally.
  const Vector6d d = PoseDifference(e.T_map_enu, run.T_map_enu);
  for (int i = 0; i < 6; ++i) {
    EXPECT_LT(std::abs(d[i]), 3 * std::sqrt(e.cov_T_map_enu(i, i)) + 1e-6) << "component " << i;
  }
  EXPECT_LT(YawError(e.T_map_enu, run.T_map_enu), 0.5 * M_PI / 180);
  EXPECT_LT(d.head<2>().norm(), 0.75);
  EXPECT_LT(std::abs(d[2]), 1.5);
  // Lever arm: the horizontal components are observed through the turns.
  const Eigen::Vector3d dl = e.lever_arm_m - run.lever_arm_m;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(dl[i]), 3 * std::sqrt(e.lever_arm_cov_m2(i, i))) << "lever " << i;
  }
  EXPECT_LT(dl.head<2>().norm(), 0.3);
}

TEST(FusionBackend, BatchRecoversTransformAndLeverArmAnalytic) {
  const SyntheticRun run = MakeRun(WhiteSpec());
  FusionConfig c = WhiteConfig(run);
  c.batch = true;
  FusionEstimator est(c);
  RunCausal(run, &est);
  EXPECT_TRUE(est.initialized());
  ExpectRecovered(run, &est);
}

TEST(FusionBackend, BatchRecoversTransformAndLeverArmAutodiff) {
  const SyntheticRun run = MakeRun(WhiteSpec());
  FusionConfig c = WhiteConfig(run);
  c.batch = true;
  c.graph.autodiff = true;
  FusionEstimator est(c);
  RunCausal(run, &est);
  ExpectRecovered(run, &est);
}

// With correlated GNSS errors and the Gauss-Markov bias states the recovery is looser but
// still within 3 sigma of what the backend reports.
TEST(FusionBackend, BatchRecoversTransformWithCorrelatedGnssErrors) {
  const SyntheticRun run = MakeRun(SyntheticSpec{});
  FusionConfig c = Config(run);
  c.batch = true;
  FusionEstimator est(c);
  RunCausal(run, &est);
  const EpochEstimate e = est.Smoothed().back();
  const Vector6d d = PoseDifference(e.T_map_enu, run.T_map_enu);
  for (int i = 0; i < 6; ++i) {
    EXPECT_LT(std::abs(d[i]), 3 * std::sqrt(e.cov_T_map_enu(i, i))) << "component " << i;
  }
  EXPECT_LT(YawError(e.T_map_enu, run.T_map_enu), 1.0 * M_PI / 180);
}

// Plain squares: the marginal prior is then the exact Schur complement (a robust loss enters
// it through its IRLS weights at the linearisation point only).
TEST(FusionBackend, WindowAgreesWithBatch) {
  const SyntheticRun run = MakeRun(WhiteSpec());
  FusionConfig cw = WhiteConfig(run), cb = WhiteConfig(run);
  cw.graph.robust = cb.graph.robust = p3::fusion::RobustLoss::kNone;
  cw.window = 15;
  cb.batch = true;
  FusionEstimator window(cw), batch(cb);
  const auto w = RunCausal(run, &window);
  RunCausal(run, &batch);
  const auto b = batch.Smoothed();
  ASSERT_FALSE(w.empty());
  ASSERT_FALSE(b.empty());
  // The newest epoch sees the same data in both: the marginal prior carries the past.
  EXPECT_LT((w.back().antenna_ecef_m - b.back().antenna_ecef_m).norm(), 0.05);
  EXPECT_LT(YawError(w.back().T_map_enu, b.back().T_map_enu), 0.05 * M_PI / 180);
  EXPECT_LT((w.back().T_map_enu.t - b.back().T_map_enu.t).norm(), 0.1);
  EXPECT_NEAR(std::sqrt(w.back().antenna_cov_ecef_m2.trace()),
              std::sqrt(b.back().antenna_cov_ecef_m2.trace()), 0.05);
}

TEST(FusionBackend, FusedBeatsGnssAndLidarAloneAndIsConsistent) {
  SyntheticSpec spec;
  spec.duration_s = 300;
  spec.gnss_sigma_h_m = 3.0;
  spec.gnss_sigma_v_m = 5.0;
  spec.lidar_sigma_m = 0.03;
  const SyntheticRun run = MakeRun(spec);
  FusionConfig c = Config(run);
  FusionEstimator est(c);
  const auto out = RunCausal(run, &est);
  const testing::Score fused = ScoreAntenna(run, out);
  EXPECT_EQ(fused.n, run.gnss.size());  // 100% availability (initialising epochs included)
  // GNSS alone.
  const core::EnuFrame enu(run.origin);
  double gnss_mae = 0;
  for (size_t k = 0; k < run.gnss.size(); ++k) {
    gnss_mae += (enu.ToEnu(run.gnss[k].pos_ecef_m) - run.antenna_enu[k]).norm();
  }
  gnss_mae /= run.gnss.size();
  // LiDAR alone, aligned at the first epoch only (truth pose at t0, dead reckoning after).
  LidarTrack track;
  for (const auto& l : run.lidar) track.Add(l);
  double lidar_mae = 0;
  for (size_t k = 1; k < run.gnss.size(); ++k) {
    Pose T;
    Matrix6d C;
    ASSERT_NE(track.Motion(run.gnss[0].t, run.gnss[k].t, true, &T, &C), Coverage::kGap);
    const Pose est_pose = run.T_enu_lidar[0] * T;
    lidar_mae += (est_pose * run.lever_arm_m - run.antenna_enu[k]).norm();
  }
  lidar_mae /= run.gnss.size() - 1;
  EXPECT_LT(fused.mae_m, 0.8 * gnss_mae) << "gnss " << gnss_mae;
  EXPECT_LT(fused.mae_m, lidar_mae) << "lidar " << lidar_mae;
  EXPECT_GE(fused.nees_in_band, 0.8);
  std::printf("fused MAE %.2f m (max %.2f), GNSS %.2f m, LiDAR-only %.2f m, NEES in band %.2f\n",
              fused.mae_m, fused.max_m, gnss_mae, lidar_mae, fused.nees_in_band);
}

// A LiDAR that loses 80% of its forward motion for 30 s with its usual 1 cm covariance (a
// street degenerate along the road): the Doppler check lets the fixes hold the track.
TEST(FusionBackend, DopplerCatchesALidarDegenerateAlongTheRoad) {
  SyntheticSpec spec;
  spec.duration_s = 120;
  spec.stall_from_s = 40;
  spec.stall_to_s = 70;
  spec.stall_share = 0.2;
  const SyntheticRun run = MakeRun(spec);
  FusionEstimator checked(Config(run));
  const testing::Score s = ScoreAntenna(run, RunCausal(run, &checked));
  FusionConfig off = Config(run);
  off.doppler_tol_m = 0;
  FusionEstimator unchecked(off);
  const testing::Score u = ScoreAntenna(run, RunCausal(run, &unchecked));
  std::printf("degenerate LiDAR: max %.2f m with the Doppler check, %.2f m without\n", s.max_m,
              u.max_m);
  EXPECT_GE(checked.counters().at("lidar_doppler_disagree"), 25u);
  EXPECT_LT(s.max_m, 6.0);
  EXPECT_GT(u.max_m, 2 * s.max_m) << "the scenario must be hard without the check";
}

// Filter covariances carry rounding asymmetry (seen: 1.8e-9 relative in p3_gnss_node's PPP):
// accepted and symmetrised, never a crash.
TEST(FusionBackend, SlightlyAsymmetricCovariancesAreUsed) {
  SyntheticRun run = MakeRun(SyntheticSpec{});
  for (auto& g : run.gnss) {
    g.cov_ecef_m2(0, 1) *= 1 + 2e-9;
    g.cov_ecef_m2(1, 2) += 1e-8 * g.cov_ecef_m2.norm();
  }
  FusionEstimator est(Config(run));
  const auto out = RunCausal(run, &est);
  EXPECT_EQ(out.size(), run.gnss.size());
  EXPECT_EQ(est.counters().count("gnss_cov_not_pd"), 0u);
}

TEST(FusionBackend, NotObservableWhileStill) {
  SyntheticSpec spec;
  spec.speed_mps = 0.0;
  spec.duration_s = 30;
  const SyntheticRun run = MakeRun(spec);
  FusionEstimator est(Config(run));
  const auto out = RunCausal(run, &est);
  EXPECT_FALSE(est.initialized());
  EXPECT_NE(est.init_reason().find("moved"), std::string::npos) << est.init_reason();
  ASSERT_EQ(out.size(), run.gnss.size());  // still reported, as GNSS fixes, flagged
  for (const auto& e : out) EXPECT_EQ(e.status, EpochStatus::kInitializing);
}

// Standing still (heading not observable), white GNSS errors: the output averages the fixes
// taken where the LiDAR shows the antenna stood, instead of repeating each fix.
TEST(FusionBackend, AveragesTheFixesWhileStandingBeforeInitialisation) {
  SyntheticSpec spec;
  spec.speed_mps = 0.0;
  spec.duration_s = 30;
  spec.gnss_bias_share = 0;
  const SyntheticRun run = MakeRun(spec);
  FusionConfig c = Config(run);
  FusionEstimator est(c);
  const auto out = RunCausal(run, &est);
  c.init_average_radius_m = 0;
  FusionEstimator raw(c);
  const auto fixes = RunCausal(run, &raw);
  ASSERT_EQ(out.size(), fixes.size());
  double err = 0, err_raw = 0;
  for (size_t k = 10; k < out.size(); ++k) {
    EXPECT_EQ(out[k].status, EpochStatus::kInitializing);
    err += (out[k].antenna_enu_m - run.antenna_enu[k]).norm();
    err_raw += (fixes[k].antenna_enu_m - run.antenna_enu[k]).norm();
  }
  EXPECT_LT(err, 0.6 * err_raw);
  std::printf("standing: mean error %.2f m averaged, %.2f m fix by fix\n", err / (out.size() - 10),
              err_raw / (out.size() - 10));
}

// GNSS as weak as the u-blox broadcast PPP (15 m / 20 m per axis) next to the gauge anchor's
// 1e10 of information: right after initialisation the information matrix is well conditioned
// for double precision (1e12) and every epoch gets a positive-definite covariance, not zeros.
TEST(FusionBackend, WeakGnssKeepsItsCovarianceAfterInitialisation) {
  SyntheticSpec spec;
  spec.duration_s = 60;
  spec.gnss_sigma_h_m = 15;
  spec.gnss_sigma_v_m = 20;
  const SyntheticRun run = MakeRun(spec);
  FusionEstimator est(Config(run));
  const auto out = RunCausal(run, &est);
  ASSERT_TRUE(est.initialized());
  EXPECT_EQ(est.counters().count("covariance_singular"), 0u);
  int fused = 0;
  for (const auto& e : out) {
    if (e.status != EpochStatus::kFused) continue;
    ++fused;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(e.antenna_cov_enu_m2);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.01) << "epoch " << e.t.Tow();
  }
  EXPECT_GT(fused, 40);
}

TEST(FusionBackend, BadInputIsCountedAndRefused) {
  const SyntheticRun run = MakeRun(SyntheticSpec{});
  FusionEstimator est(Config(run));
  const auto clean = [&] {
    FusionEstimator ref(Config(run));
    return ScoreAntenna(run, RunCausal(run, &ref));
  }();
  std::vector<EpochEstimate> out;
  size_t li = 0;
  for (size_t k = 0; k < run.gnss.size(); ++k) {
    const double wall = run.gnss[k].t - run.t0;
    while (li < run.lidar.size() && run.lidar[li].t_cur - run.t0 <= wall + 0.2) {
      LidarRelative l = run.lidar[li];
      est.AddLidar(l, wall);
      if (li == 300) {  // the same scan again, and one out of time order
        EXPECT_FALSE(est.AddLidar(l, wall));
        LidarRelative old = run.lidar[li - 5];
        EXPECT_FALSE(est.AddLidar(old, wall));
      }
      if (li == 400) {
        LidarRelative bad = run.lidar[li + 1];
        bad.cov(2, 2) = -1;
        EXPECT_FALSE(est.AddLidar(bad, wall));
        bad = run.lidar[li + 1];
        bad.T_prev_cur.t.x() = std::nan("");
        EXPECT_FALSE(est.AddLidar(bad, wall));
      }
      ++li;
    }
    GnssInput g = run.gnss[k];
    if (k == 40) g.pos_ecef_m.x() = std::nan("");
    if (k == 50) g.cov_ecef_m2(1, 1) = -4;
    if (k == 60) g.pos_ecef_m += Eigen::Vector3d(7000, -5000, 5000);  // ~10 km jump
    const bool ok = est.AddGnss(g, wall);
    if (k == 40 || k == 50) {
      EXPECT_FALSE(ok);
    }
    for (auto& e : est.Poll(wall + 0.2)) out.push_back(e);
  }
  for (auto& e : est.Flush()) out.push_back(e);
  const auto& n = est.counters();
  EXPECT_EQ(n.at("gnss_nonfinite"), 1u);
  EXPECT_EQ(n.at("gnss_cov_not_pd"), 1u);
  EXPECT_EQ(n.at("gnss_jump"), 1u);
  EXPECT_EQ(n.at("lidar_out_of_order"), 2u);
  EXPECT_EQ(n.at("lidar_cov_not_pd"), 1u);
  EXPECT_EQ(n.at("lidar_nonfinite"), 1u);
  // State not corrupted: the run scores as the clean one (two epochs fewer).
  const testing::Score s = ScoreAntenna(run, out);
  EXPECT_EQ(s.n, run.gnss.size() - 2);
  EXPECT_LT(s.max_m, std::max(2.0 * clean.max_m, 1.0));
  EXPECT_LT(s.mae_m, 1.2 * clean.mae_m + 0.05);
}

// Runs with the SLAM down over [lidar_from, lidar_to) and GNSS down over [gnss_from, gnss_to)
// (seconds from the start); counts the epochs by status.
struct GapRun {
  std::vector<EpochEstimate> out;
  int lidar_only = 0, gnss_only = 0;
};
GapRun RunWithGaps(const SyntheticRun& run, FusionEstimator* est, double lidar_from,
                   double lidar_to, double gnss_from, double gnss_to) {
  GapRun g;
  size_t li = 0;
  for (size_t k = 0; k < run.gnss.size(); ++k) {
    const double wall = run.gnss[k].t - run.t0;
    while (li < run.lidar.size() && run.lidar[li].t_cur - run.t0 <= wall + 0.2) {
      const double tl = run.lidar[li].t_cur - run.t0;
      if (tl < lidar_from || tl >= lidar_to) est->AddLidar(run.lidar[li], tl);
      ++li;
    }
    if (wall < gnss_from || wall >= gnss_to) est->AddGnss(run.gnss[k], wall);
    for (auto& e : est->Poll(wall + 0.2)) {
      if (e.status == EpochStatus::kLidarOnly) ++g.lidar_only;
      if (e.status == EpochStatus::kGnssOnly) ++g.gnss_only;
      g.out.push_back(e);
    }
  }
  for (auto& e : est->Flush()) g.out.push_back(e);
  return g;
}

TEST(FusionBackend, LidarGapFallsBackOnGnssAndResumes) {
  const SyntheticRun run = MakeRun(SyntheticSpec{});
  FusionEstimator est(Config(run));
  const GapRun g = RunWithGaps(run, &est, 50, 65, 1e9, 1e9);
  const testing::Score s = ScoreAntenna(run, g.out);
  EXPECT_EQ(s.n, run.gnss.size());  // 100% availability
  EXPECT_GE(g.gnss_only, 14);
  EXPECT_LE(g.gnss_only, 16);
  EXPECT_GE(est.counters().at("epochs_lidar_absent"), 14u);
  // GNSS alone is the 1 m / 2 m noise of the fixes; LiDAR factors are back after the gap.
  EXPECT_LT(s.max_m, 6.0);
  EXPECT_EQ(g.out.back().status, EpochStatus::kFused);
  EXPECT_GE(g.out.back().lidar_factors, 18);
}

// The SLAM's first pose follows the first fix by its latency: the first epochs wait for it
// (lidar_wait_s) instead of being fused without LiDAR because none has come yet, so a
// replay gives the same states whichever input the transport delivers first.
TEST(FusionBackend, FirstFixWaitsForTheFirstLidarPose) {
  const SyntheticRun run = MakeRun(SyntheticSpec{});
  FusionConfig cfg = Config(run);
  cfg.lidar_wait_s = 5.0;
  FusionEstimator est(cfg);
  // Three GNSS epochs arrive 0.1 s apart before any LiDAR.
  for (size_t k = 0; k < 3; ++k) est.AddGnss(run.gnss[k], 0.1 * static_cast<double>(k));
  EXPECT_TRUE(est.Poll(0.3).empty());
  size_t li = 0;
  while (li < run.lidar.size() && run.lidar[li].t_cur < run.gnss[2].t + 0.2)
    est.AddLidar(run.lidar[li++], 0.5);
  const std::vector<EpochEstimate> out = est.Poll(0.5);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(est.counters().count("epochs_lidar_absent"), 0u);
  EXPECT_EQ(est.counters().count("epochs_lidar_late"), 0u);
  // Without any LiDAR, lidar_timeout_s after the first fix the epochs go on from GNSS alone.
  FusionEstimator alone(cfg);
  alone.AddGnss(run.gnss[0], 0.0);
  EXPECT_TRUE(alone.Poll(cfg.lidar_timeout_s - 0.1).empty());
  EXPECT_EQ(alone.Poll(cfg.lidar_timeout_s + 0.1).size(), 1u);
  EXPECT_EQ(alone.counters().at("epochs_lidar_absent"), 1u);
}

TEST(FusionBackend, GnssGapDeadReckonsOnLidar) {
  const SyntheticRun run = MakeRun(SyntheticSpec{});
  FusionEstimator est(Config(run));
  const GapRun g = RunWithGaps(run, &est, 1e9, 1e9, 80, 95);
  const testing::Score s = ScoreAntenna(run, g.out);
  EXPECT_EQ(s.n, run.gnss.size());
  EXPECT_GE(g.lidar_only, 14);
  EXPECT_GE(est.counters().at("epochs_from_lidar"), 14u);
  EXPECT_LT(s.max_m, 5.0);
}

TEST(FusionBackend, BothGapsKeepEveryEpoch) {
  const SyntheticRun run = MakeRun(SyntheticSpec{});
  FusionEstimator est(Config(run));
  const GapRun g = RunWithGaps(run, &est, 50, 65, 80, 95);
  const testing::Score s = ScoreAntenna(run, g.out);
  EXPECT_EQ(s.n, run.gnss.size());
  EXPECT_GE(g.gnss_only, 14);
  EXPECT_GE(g.lidar_only, 14);
  // The LiDAR restarts with a heading and tilt the GNSS-only stretch could not keep: the dead
  // reckoning that follows drifts more than after a clean run, but stays bounded.
  EXPECT_LT(s.max_m, 12.0);
}

}  // namespace
}  // namespace p3::fusion
