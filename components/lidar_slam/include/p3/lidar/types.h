// Plain data types of the LiDAR SLAM library: scan in, pose with covariance out.
// No DDS and no PCL here: a node only converts messages to and from these structs.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "p3/core/time.h"

namespace p3::lidar {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// One LiDAR return. ring < 0 and NaN time_s mean "not given" (see LidarScan flags).
struct PointXYZIRT {
  float x = 0, y = 0, z = 0;  // [m], sensor frame
  float intensity = 0;
  int32_t ring = -1;  // laser index as given by the driver (any numbering)
  float time_s = 0;   // offset of this return from LidarScan::stamp [s]
};

// One sweep. stamp = time of the first return (as PointCloud.header.stamp in idl/).
struct LidarScan {
  core::GpsTime stamp;
  std::vector<PointXYZIRT> points;
  bool has_ring = false;       // ring field valid
  bool has_time = false;       // time_s field valid
  int ring_count = 0;          // number of beams (16/32/64/128), 0 if unknown
  double scan_period_s = 0.1;  // sweep duration [s]
};

// Outcome of one Process() call. Anything but kOk/kInitialized means the scan was not used
// (rejected), the registration was weak or disagreed with the motion prior (kDegenerate: the
// prior carries the weak directions), or the pose is only predicted (kRegistrationFailed).
enum class ScanStatus : uint8_t {
  kOk = 0,
  kInitialized,         // first valid scan: map frame defined, pose = identity
  kEmptyCloud,          // no points at all
  kTooFewPoints,        // fewer valid points than LidarParams::min_valid_points
  kRepeatedTimestamp,   // stamp equal to the previous scan's
  kTimeWentBackwards,   // stamp earlier than the previous scan's
  kSingleRing,          // all returns on one ring: no 3D structure
  kTooFewFeatures,      // not enough edge/planar features to register
  kDegenerate,          // registration under-constrained: constant-velocity prediction used
  kRegistrationFailed,  // registration did not converge: prediction used
};
const char* ToString(ScanStatus s);
inline bool IsRejected(ScanStatus s) {
  return s != ScanStatus::kOk && s != ScanStatus::kInitialized && s != ScanStatus::kDegenerate &&
         s != ScanStatus::kRegistrationFailed;
}

constexpr uint8_t kPointUnused = 0, kPointUsed = 1, kPointMoving = 2;

// Per-scan counters (nothing is dropped silently, docs/DEVELOPING.md "Errors and counters").
struct ScanCounters {
  uint64_t input_points = 0;
  uint64_t nonfinite_points = 0;     // NaN or inf coordinate
  uint64_t out_of_range_points = 0;  // closer than min_range_m or beyond max_range_m
  uint64_t bad_ring_points = 0;      // ring outside the range image
  uint64_t overwritten_points = 0;   // two returns in one range-image cell (closer kept)
  uint64_t projected_points = 0;
  uint64_t ground_points = 0;
  uint64_t clustered_points = 0;      // in kept clusters
  uint64_t small_cluster_points = 0;  // dropped as clutter
  uint64_t edge_features = 0, surf_features = 0;
  uint64_t dynamic_tested = 0, dynamic_in_free_space = 0;  // returns tested, found in front
  uint64_t dynamic_clusters = 0, dynamic_points = 0;       // rejected as moving
  uint64_t unconfirmed_clusters = 0;  // set aside: no evidence of being static (dynamic.h)
  uint64_t odom_correspondences = 0, map_correspondences = 0;
  int odom_iterations = 0, map_iterations = 0;
  int rings = 0;  // rings of the range image
  std::vector<std::pair<std::string, uint64_t>> ToList() const;
};

// CPU time (calling thread) of each stage of one scan [ms].
struct StageTimes {
  double project_ms = 0, ground_ms = 0, segment_ms = 0, dynamic_ms = 0, features_ms = 0;
  double deskew_ms = 0;
  double odometry_ms = 0, mapping_ms = 0, covariance_ms = 0, total_ms = 0;
  std::vector<std::pair<std::string, double>> ToList() const;
};

// The terms the relative covariance is formed from (motion_prior.h ReportedStepCovariance), kept
// per scan so that the model can be calibrated against the truth offline
// (tools/lidar/calibrate_rel_cov.py, docs/results/lidar.md "Session 6").
struct CovarianceTerms {
  bool registered = false;  // a registration (scan-to-scan or scan-to-map) gave the step
  bool fused = false;       // the constant-velocity prior was fused (prior, innovation valid)
  double step_m = 0, step_rad = 0;         // |t| and rotation angle of the output step T_prev_cur
  Matrix6d censi = Matrix6d::Zero();       // Censi covariance of the scan-to-scan solve (0: failed)
  Matrix6d map = Matrix6d::Zero();         // s2 H^-1 of the final solve (scan-to-map when mapped)
  Matrix6d prior = Matrix6d::Zero();       // covariance P of the constant-velocity prediction
  Vector6d innovation = Vector6d::Zero();  // PoseError(T_prev_cur_registration, prediction)
  Matrix6d gain = Matrix6d::Zero();        // K of the fusion (PriorFusion::gain)
};

// Output for one scan. Covariances: order (x, y, z, rx, ry, rz), position in the parent
// frame, rotation as a left perturbation R = Exp(dr) * R_hat (docs/DEVELOPING.md).
struct OdometryResult {
  ScanStatus status = ScanStatus::kEmptyCloud;
  std::string message;      // human readable reason for a non-OK status
  core::GpsTime stamp;      // = LidarScan::stamp (poses refer to the sweep start)
  uint64_t seq = 0;         // index of the input scan (0-based, counts rejected ones)
  bool pose_valid = false;  // false when rejected: poses below are the last valid ones
  Eigen::Isometry3d T_map_lidar = Eigen::Isometry3d::Identity();
  Matrix6d cov_map_lidar = Matrix6d::Zero();
  // Relative pose from the previous accepted scan (stamp prev_stamp) to this one.
  core::GpsTime prev_stamp;
  Eigen::Isometry3d T_prev_cur = Eigen::Isometry3d::Identity();
  // Reported (calibrated, LidarParams::rel_*) covariance of T_prev_cur; the weighting one
  // (LidarParams::cov_*, fused with the prior) is what cov_map_lidar composes.
  Matrix6d cov_prev_cur = Matrix6d::Zero();
  Matrix6d cov_prev_cur_weighting = Matrix6d::Zero();
  Matrix6d cov_prev_cur_svd = Matrix6d::Zero();      // Algorithm 1 (SVD Jacobian)
  Matrix6d cov_prev_cur_hessian = Matrix6d::Zero();  // Censi-style, normal equations
  // Registration alone (before the motion prior): its step and calibrated covariance.
  Eigen::Isometry3d T_prev_cur_registration = Eigen::Isometry3d::Identity();
  Matrix6d cov_prev_cur_registration = Matrix6d::Zero();
  CovarianceTerms cov_terms;
  // Degeneracy of the registration (motion_prior.h WeakDirections): eigenvalues (ascending) of
  // its information in the metric of LidarParams::degenerate_sigma_m / _rad; directions under 1
  // count in degenerate_dims, the weakest is weakest_direction (unit, that metric). The motion
  // prior then dominates there and cov_prev_cur grows there.
  int degenerate_dims = 0;
  Vector6d info_ratio = Vector6d::Zero();
  Vector6d weakest_direction = Vector6d::Zero();
  double innovation_chi2 = 0;  // registration vs constant-velocity prediction, 6 dof
  bool is_keyframe = false;
  bool loop_closed = false;      // this keyframe closed a loop (T_map_lidar is the corrected pose)
  double loop_correction_m = 0;  // how far the closure moved it
  std::string loop_message;      // a loop candidate was checked: the verdict, else empty
  StageTimes times;
  ScanCounters counters;
  // Per input point (LidarParams::report_dynamic_points): kPointUnused (not projected, or in a
  // cluster too small to keep), kPointUsed (ground or a kept cluster: feature candidate),
  // kPointMoving (in a cluster rejected as moving).
  std::vector<uint8_t> dynamic_points;
};

}  // namespace p3::lidar
