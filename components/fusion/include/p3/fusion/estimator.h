// The loosely coupled backend as one object (paper section III-F, Fig. 1's backend): GNSS
// fixes and LiDAR relative poses in, one fused state per GNSS epoch out. It checks every
// input (bad ones are refused with a named counter), aligns the LiDAR to the GNSS epochs
// (lidar_track.h: waiting a bounded time for the scan after the epoch, else extrapolating or
// going on without LiDAR), initialises T_map_enu once it is observable (initializer.h),
// solves the sliding window (or the whole graph in batch mode) and reports the epoch's pose,
// antenna position, T_map_enu and lever arm with their covariances. Epochs come from the
// GNSS stream; while GNSS is absent, from the LiDAR at the nominal GNSS period.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "p3/core/geodesy.h"
#include "p3/core/time.h"
#include "p3/fusion/initializer.h"
#include "p3/fusion/lidar_track.h"
#include "p3/fusion/pose_graph.h"

namespace p3::fusion {

struct GnssInput {
  core::GpsTime t;
  bool has_fix = true;  // false: the receiver epoch had no fix (SOL_NONE)
  Eigen::Vector3d pos_ecef_m = Eigen::Vector3d::Zero();  // antenna
  Eigen::Matrix3d cov_ecef_m2 = Eigen::Matrix3d::Identity();
  uint8_t mode = 0;         // SOL_* of idl/gnss.idl
  uint8_t raim_status = 0;  // RAIM_* of idl/gnss.idl
  int num_sats = 0;
  bool has_velocity = false;  // Doppler velocity of the antenna
  Eigen::Vector3d vel_ecef_mps = Eigen::Vector3d::Zero();
};

enum class EpochStatus { kInitializing, kFused, kGnssOnly, kLidarOnly };
const char* ToString(EpochStatus s);

struct EpochEstimate {
  core::GpsTime t;
  EpochStatus status = EpochStatus::kInitializing;
  bool causal = true;  // false: smoothed by later data (batch / Smoothed())
  Pose T_enu_lidar;
  Matrix6d cov_enu_lidar = Matrix6d::Zero();  // (dt, dtheta) in ENU
  Eigen::Vector3d antenna_enu_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d antenna_cov_enu_m2 = Eigen::Matrix3d::Zero();
  Eigen::Vector3d antenna_ecef_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d antenna_cov_ecef_m2 = Eigen::Matrix3d::Zero();
  Eigen::Vector3d lidar_ecef_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d lidar_cov_ecef_m2 = Eigen::Matrix3d::Zero();
  Pose T_map_enu;
  Matrix6d cov_T_map_enu = Matrix6d::Zero();
  Eigen::Vector3d lever_arm_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d lever_arm_cov_m2 = Eigen::Matrix3d::Zero();
  int gnss_factors = 0, lidar_factors = 0;
  double final_cost = 0;
  double solve_ms = 0;
  bool gnss_used = false;   // this epoch's fix entered the graph
  bool lidar_used = false;  // LiDAR motion links this epoch to the previous one
  uint8_t gnss_mode = 0, gnss_raim_status = 0;
  double gnss_variance_factor = 1;  // scale applied to the GNSS covariances (adaptive)
};

struct FusionConfig {
  GraphConfig graph;
  TrackConfig track;
  InitConfig init;
  int window = 20;     // epochs in the sliding window (--window N)
  bool batch = false;  // keep every epoch (--batch): full-batch smoothing
  int max_iterations = 10;
  int batch_final_iterations = 50;
  Eigen::Vector3d lever_arm_m = Eigen::Vector3d::Zero();  // prior P_G^L (--lever-arm)
  double lever_arm_sigma_m = 0.3;
  // Prior on the map frame's roll/pitch against ENU (2 deg): a road vehicle's LiDAR starts
  // within the road grade and its mounting tolerance of level.
  double tilt_sigma_rad = 0.035;
  double anchor_sigma_m = 1e-3, anchor_sigma_rad = 1e-5;  // gauge of the map frame
  // GNSS covariance as used: scale * cov + floor^2 I (ENU).
  double gnss_cov_scale = 1.0;
  double gnss_sigma_floor_m = 0.3;
  // Time-correlated GNSS error (gnss_bias.h): this share of each fix's covariance is a
  // Gauss-Markov bias with this correlation time (0: white fixes, the paper's Eq. r1).
  // Measured on the UrbanNav u-blox SPP/PPP against SPAN: error autocorrelation 0.99 at 1 s,
  // 0.5 at 16 s (horizontal) to 32 s (vertical).
  double gnss_bias_share = 0.9;
  double gnss_bias_tau_s = 30.0;
  // Innovation-based variance factor of the GNSS covariances over this many recent fixes
  // (0: off), within [min, max].
  int gnss_adaptive_window = 0;
  double gnss_variance_factor_min = 0.05, gnss_variance_factor_max = 100;
  // Gates on the fix against the prediction (window + LiDAR motion): chi-square on the
  // innovation (3 dof; 0 disables) and an absolute jump; `gate_reset_after` consecutive
  // refusals re-admit the next fix within max_jump_m.
  double gnss_gate_chi2 = 21.1;  // 3 dof, p = 1e-4
  double max_jump_m = 500;
  int gate_reset_after = 5;
  // At such a re-admission the LiDAR link of that epoch is replaced by the gap's motion prior:
  // a LiDAR that drifted while claiming a small covariance (a street with structure on one side
  // only) otherwise keeps the fused track on its side of every later fix.
  bool break_lidar_on_gate_reset = true;
  // Doppler check of the LiDAR motion between GNSS epochs: the LiDAR's horizontal displacement
  // (through T_map_enu) against the GNSS Doppler velocity's (trapezoid over the interval).
  // Beyond doppler_tol_m + doppler_tol_frac * |displacement| the LiDAR step's translation
  // covariance grows along the disagreement (2 sigma = the disagreement): the Doppler is free
  // of the code's NLOS biases, a LiDAR degenerate along a street (co-moving cars, facades
  // without gaps) is not, and its covariance does not say so. doppler_tol_m 0 disables.
  double doppler_tol_m = 1.0, doppler_tol_frac = 0.2;
  double max_speed_mps = 70;  // faster LiDAR motion or GNSS steps are refused
  // LiDAR motion covariance as used: scale * cov + (drift * distance)^2 per step. The rotation
  // term from the measured heading drift of the LiDAR SLAM on the urbannav-tst-hybrid run
  // (0.116 rad over 1986 m in ~1 m steps: 2.6e-3 rad per step); 1e-4 trusted the LiDAR's
  // heading 20x too much and let it drag P3-LOAM 20 m off where the PPP was weak (hybrid
  // P3-LOAM 11.2 -> 7.3 m MAE, SPP-LOAM 7.5 -> 6.4 m; urban-canyon-small 6.87 -> 7.01 m).
  double lidar_cov_scale = 1.0;
  double lidar_drift_m_per_m = 0.005;
  double lidar_drift_rad_per_m = 2e-3;
  // Random-walk motion prior between epochs without LiDAR (per second).
  double gap_sigma_mps = 15.0;
  double gap_sigma_radps = 0.3;        // yaw
  double gap_tilt_sigma_radps = 0.01;  // roll/pitch against the vertical
  // Synchronisation (seconds of the caller's wall clock).
  double lidar_wait_s = 0.5;      // a GNSS epoch waits this long for the LiDAR to reach it
  double lidar_timeout_s = 2.0;   // no LiDAR input for this long: LiDAR absent
  double gnss_timeout_s = 2.0;    // no GNSS input for this long: epochs from the LiDAR
  double nominal_period_s = 1.0;  // GNSS epoch period used while GNSS is absent
  int max_nodes_uninitialised = 600;
  // Before initialisation the output is the fix itself, or while the LiDAR shows the antenna
  // standing (within this radius of the earlier fixes' positions in the map) their average;
  // its covariance keeps the bias share of one fix (the errors are slow). 0: the fix itself.
  double init_average_radius_m = 1.0;
  std::optional<core::Llh> enu_origin;  // default: the first accepted fix
};

class FusionEstimator {
 public:
  explicit FusionEstimator(const FusionConfig& cfg);
  ~FusionEstimator();

  // Inputs with their arrival time on the caller's clock (wall_s). False: refused (counted).
  bool AddGnss(const GnssInput& in, double wall_s, std::string* why = nullptr);
  bool AddLidar(const LidarRelative& in, double wall_s, std::string* why = nullptr);
  // Processes every epoch that is ready at wall_s; returns their causal estimates.
  std::vector<EpochEstimate> Poll(double wall_s);
  // End of data: processes every pending epoch without waiting (batch: final solve too).
  std::vector<EpochEstimate> Flush();
  // Smoothed estimates of every epoch still in the graph (the whole run in batch mode).
  std::vector<EpochEstimate> Smoothed();

  bool initialized() const { return initialized_; }
  const std::string& init_reason() const { return init_reason_; }
  const std::map<std::string, uint64_t>& counters() const { return counters_; }
  const FusionConfig& config() const { return cfg_; }
  std::optional<core::Llh> enu_origin() const;
  size_t pending_gnss() const { return pending_.size(); }

 private:
  struct Pending {
    GnssInput in;
    double arrival_wall_s;
  };
  struct NodeInfo;
  bool CheckGnss(const GnssInput& in, std::string* why);
  std::optional<EpochEstimate> ProcessEpoch(const core::GpsTime& t, const GnssInput* fix,
                                            bool force);
  // Doppler check of the LiDAR step (FusionConfig::doppler_tol_m): inflates C_rel, moves the
  // guess along the disagreement; remembers the fix's velocity for the next epoch.
  // prev: the previous node's pose when the step is LiDAR-linked (else only remembered).
  void DopplerCheck(const GnssInput& fix, const Pose* prev, const Pose& T_rel, double dt,
                    Matrix6d* C_rel, Pose* guess);
  bool GateFix(const GnssInput& fix, const Pose& guess, const Pose* T_rel, const Matrix6d& C_rel,
               double dt, Eigen::Vector3d* p_enu, Eigen::Matrix3d* cov_enu);
  void TryInitialize();
  // While T_NM is not observable: the fixes of the current LiDAR-linked run whose antenna
  // stood within FusionConfig::init_average_radius_m of where it is now, averaged.
  void AverageWhileInitializing(Eigen::Vector3d* p_enu, Eigen::Matrix3d* cov_enu) const;
  void Marginalize();
  Matrix6d LidarFactorCov(const Pose& T, const Matrix6d& cov) const;
  Matrix6d AnchorSqrtInfo() const;
  void AdaptVarianceFactor(double nis);
  double BiasShare() const;
  void AddGnssFactor(int64_t node, const core::GpsTime& t, const Eigen::Vector3d& p_enu,
                     const Eigen::Matrix3d& cov_enu);
  EpochEstimate Estimate(int64_t node, const PoseGraph::Marginals& m, bool causal) const;
  void Count(const std::string& name) { ++counters_[name]; }
  void Reset(const std::string& why);

  FusionConfig cfg_;
  LidarTrack track_;
  uint64_t last_lidar_session_ = 0;  // map session of the newest LiDAR motion
  std::unique_ptr<PoseGraph> graph_;
  std::unique_ptr<core::EnuFrame> enu_;
  std::deque<Pending> pending_;
  std::map<int64_t, NodeInfo> info_;
  bool initialized_ = false;
  std::string init_reason_ = "no GNSS fix yet";
  std::optional<core::GpsTime> last_epoch_;      // newest node's epoch
  std::optional<core::GpsTime> last_gnss_t_;     // newest GNSS input accepted
  std::optional<Eigen::Vector3d> last_fix_enu_;  // newest fix that entered (or would)
  std::optional<core::GpsTime> last_fix_t_;
  double last_lidar_wall_s_ = -1e300, last_gnss_wall_s_ = -1e300;
  int consecutive_refusals_ = 0;
  bool gate_reset_now_ = false;  // the last GateFix re-admitted a fix after refusals
  std::optional<Eigen::Vector3d> last_vel_enu_;  // Doppler velocity of the previous fix
  std::optional<core::GpsTime> last_vel_t_;
  std::optional<int64_t> last_bias_node_;  // newest node with a GNSS bias state
  std::deque<double> recent_nis_;
  double gnss_variance_factor_ = 1.0;
  EpochEstimate last_estimate_;
  bool has_last_estimate_ = false;
  std::map<std::string, uint64_t> counters_;
};

}  // namespace p3::fusion
