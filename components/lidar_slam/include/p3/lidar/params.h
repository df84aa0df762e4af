// Tuning of the LiDAR pipeline (LeGO-LOAM defaults where it has one).
#pragma once

#include <cmath>

namespace p3::lidar {

// Beam layout, used when a scan has no ring field.
enum class SensorModel {
  kAuto,     // from ring field, else from the sweep order (KITTI), else from elevations
  kVlp16,    // -15..+15 deg, 2 deg
  kHdl32,    // -30.67..+10.67 deg, 1.333 deg
  kHdl64,    // HDL-64E: +2..-8.33 deg (1/3 deg), -8.83..-24.33 deg (1/2 deg)
  kUniform,  // uniform_rings between uniform_min/max_elev_deg
};

// Polar measurement noise of one return (Algorithm 1 input Lambda_P, Lambda_Q).
struct PolarNoise {
  double range_m = 0.02;           // 1-sigma range noise
  double vertical_rad = 0.5e-3;    // 1-sigma elevation noise
  double horizontal_rad = 0.5e-3;  // 1-sigma azimuth noise
};

// Loop closure of the keyframes (loop_closure.h).
struct LoopClosureParams {
  double search_radius_m = 10;    // an old keyframe this close (current estimate) is a candidate
  double min_travel_m = 40;       // ... if at least this much path lies between the two
  int submap_half_width = 3;      // submap: candidate keyframe +- this many keyframes
  double submap_voxel_m = 0.4;    // planar points of the submap
  double max_corr_dist_m = 2.0;   // association radius of the coarse verification step
  double fine_corr_dist_m = 0.5;  // ... and of the fine step from its result
  int max_iterations = 30;
  double max_rms_m = 0.15;          // verified: point-to-primitive RMS at the solution below this
  int min_correspondences = 200;    // ... with at least this many matches, not degenerate,
  double min_match_fraction = 0.3;  // ... and this share of the newest keyframe's points matched
  double huber_sigmas = 3;          // loss of loop edges (whitened residual)
  double cov_floor_m2 = 1e-6, cov_floor_rad2 = 1e-8;
  PolarNoise noise;
};

// Rejection of returns on moving objects (dynamic.h): a cluster of the range image is moving
// when enough of its returns lie in space that an earlier sweep saw free (its rays passed
// through them to a farther surface), judged from the constant-velocity prediction.
struct DynamicParams {
  bool enabled = true;
  int lag_short = 3, lag_long = 10;  // earlier sweeps tested against [scans back]
  // "In front of" a reference sweep: closer by more than margin_m + margin_per_m * range than
  // what every ray hit of the two rings around the return's elevation, over the two columns
  // around its azimuth and azimuth_halo more on each side (any of them empty: unknown). The halo
  // keeps thin static objects (poles, trunks) when the prediction is a column or two off.
  double margin_m = 0.3, margin_per_m = 0.02;
  int azimuth_halo = 2;
  double max_range_m = 60;  // returns farther away are not tested
  // A cluster is moving when at least min_votes and min_vote_fraction of its tested returns
  // lie in front; only clusters of a vehicle's size are candidates (buildings are not).
  int min_votes = 3;
  double min_vote_fraction = 0.2;
  double max_extent_m = 14, max_height_m = 5;
  // Until the first step is registered, vehicle-sized clusters are set aside (a vehicle that
  // starts in traffic at speed can lock onto the cars beside it: step 0 instead of 1.2 m). Off:
  // measured mixed (open park 30 s: 2 of 4 seeds better, 1 worse; the 95 s run and
  // urban-canyon-small worse), docs/results/lidar.md.
  bool set_aside_at_start = false;
  // After a weak (degenerate or disagreeing) step the test still runs while the predicted
  // step's largest translation sigma stays below this (its 3 sigma widen the margin); 0: never.
  // On by default since session 10 together with require_static_evidence, ground_reject_feet
  // and first_step_free_space (34 simulated runs, docs/results/lidar.md "Session 10").
  double after_weak_max_sigma_m = 0.2;
  // Positive evidence: where the test runs, a vehicle-sized cluster not found moving is used
  // only when at least min_seen_fraction of its tested returns lie on what the lag_long sweep
  // saw (a ray around its direction ends within the margin). A car driving along at the ego's
  // speed is never in space seen free (the earlier sweep saw the car itself, nearer, in that
  // direction): it lacks this evidence and is set aside. Costs rejection precision in the city
  // (static facade pieces first seen within the last second are set aside too: 0.88 -> 0.56
  // on urban-canyon-small), docs/results/lidar.md "Session 8" and "Session 10".
  bool require_static_evidence = true;
  double min_seen_fraction = 0.3;
  // ... except while the predicted step turns more than this [rad] (0.02 per 0.1 s sweep:
  // 11.5 deg/s): at the end of a turn, facades newly in view were set aside and the yaw
  // overshot (urban-canyon-long: three 7.5 deg steps, 73.7 m end error; 5.5 m with it).
  double evidence_max_turn_rad = 0.02;
};

enum class CovarianceMethod { kSvdJacobian, kHessian };

struct LidarParams {
  // Range image.
  SensorModel sensor = SensorModel::kAuto;
  int uniform_rings = 64;
  double uniform_min_elev_deg = -25.0, uniform_max_elev_deg = 3.0;
  int horizontal_bins = 0;  // 0 = from points per ring (rounded to a multiple of 8)
  double min_range_m = 1.0, max_range_m = 120.0;
  int min_valid_points = 500;
  // Ground: rings below this nominal elevation are searched (LeGO-LOAM groundScanInd).
  double ground_max_elev_deg = -1.0;
  double ground_max_slope_deg = 10.0;
  // A point is ground only when none of its links to the rings below and above it is steep
  // (LeGO-LOAM labels both ends of every flat link, so the lowest return on a car's or a
  // wall's side, a flat link away from the road point before it, became ground).
  bool ground_reject_feet = true;
  // Clusters (LeGO-LOAM segmentTheta / 30-point rule / 5 points over 3 rings).
  double segment_theta_deg = 60.0;
  int min_cluster_points = 30, min_cluster_points_multi_ring = 5, min_cluster_rings = 3;
  // Features by curvature (LOAM): per ring, per sector.
  int feature_sectors = 6;
  int sharp_per_sector = 2, less_sharp_per_sector = 20, flat_per_sector = 4;
  double edge_threshold = 0.1, surf_threshold = 0.1;
  double less_flat_voxel_m = 0.4;
  // Deskew from per-point time with a constant-velocity model (LOAM TransformToStart).
  bool deskew = true;
  // Without a time field, per-point time from the azimuth swept since each ring's first return
  // (spinning LiDAR, direction from the point order; LOAM scanRegistration), so deskew still runs.
  bool azimuth_time = true;
  // Registration (Gauss-Newton on SE(3), point-to-line and point-to-plane, Huber weights).
  int odom_max_iterations = 8, map_max_iterations = 6;
  int reassociate_every = 2;          // scan-to-scan: nearest neighbours every this many iterations
  int map_reassociate_every = 2;      // scan-to-map
  double max_corr_dist_m = 1.0;       // scan-to-map
  double odom_max_corr_dist_m = 2.0;  // scan-to-scan (first guess can be 1 m off)
  double huber_delta_m = 0.1;
  double max_residual_m = 0.3;
  int min_correspondences = 50;
  double degenerate_eigen = 10.0;  // min eigenvalue of J^T J below this: degenerate
  // A source point keeps its fitted primitive while it moves less than this (or than the exact
  // radius of its neighbour search, RegistrationOptions::reuse_match_dist_m): 3 cm, under a
  // tenth of the 0.4 m map and feature voxels (no measurable drift change on the simulator).
  double reuse_match_dist_m = 0.03;
  // Scan-to-map stops when a step moves less than this (LeGO-LOAM: 0.05 deg, 0.05 cm; the
  // odometry keeps RegistrationOptions' tighter defaults: its correspondences feed the
  // covariance).
  double map_converge_dt_m = 5e-4, map_converge_dr_rad = 5e-5;
  // Local map of keyframes.
  bool mapping = true;
  // Scan-to-map every this many scans (LeGO-LOAM maps at most every 0.3 s, i.e. 3 at 10 Hz);
  // between them T_map_lidar follows the odometry. 1 = every scan. docs/results/lidar.md has
  // the measured cost and drift for 1-3.
  int map_every_scans = 1;
  double keyframe_dist_m = 1.0, keyframe_angle_deg = 10.0;
  int map_keyframes = 25;
  // The map's KD-trees are rebuilt every this many keyframes (the voxel map takes each one):
  // 2 halves the keyframe cost at the same drift on the simulator scenes (docs/results/lidar.md).
  int map_rebuild_keyframes = 2;
  double map_edge_voxel_m = 0.2, map_surf_voxel_m = 0.4;
  double map_source_surf_voxel_m = 0.6;  // downsampling of the current surf points for mapping
  // Covariance.
  PolarNoise noise;
  // Output estimator. Censi by default: in the Monte Carlo check of a real registration
  // (tests/lidar_slam/test_montecarlo.cpp) Algorithm 1 is over-confident (NEES 68 vs 5.9).
  CovarianceMethod covariance = CovarianceMethod::kHessian;
  double cov_floor_m2 = 1e-8, cov_floor_rad2 = 1e-10;  // keeps covariances positive definite
  // Relative-pose covariance of the registration (cov_prev_cur before the motion prior): Censi
  // holds the sensor noise only; the model term adds what it ignores (correspondence errors,
  // map blur, deskew, residual moving objects), from the scan-to-map solution:
  //   C_reg = censi_scale^2 C_censi + residual_scale^2 s2 H_map^-1 + Q_step,
  // s2 = mean squared scan-to-map residual, H_map = its J^T W J (unit residual variance), Q_step
  // diagonal: sigma_t = step_t_m + step_t_per_m |t_step| per position axis, sigma_r =
  // step_r_rad + step_r_per_m |t_step| per rotation axis. Calibrated on simulated runs against
  // the truth (relative-pose NEES, docs/results/lidar.md); other sensors may need other values.
  double cov_censi_scale = 1.0, cov_residual_scale = 3.0;
  double cov_step_t_m = 0.003, cov_step_t_per_m = 0.005;  // [m], [-]
  double cov_step_r_rad = 2e-4, cov_step_r_per_m = 2e-4;  // [rad], [rad/m]
  // The cov_* terms above weight the registration against the motion prior (the gain K of the
  // fusion, the degeneracy flag, the moving-object margin, the loop-closure edges); they are
  // tuned for accuracy and left as they are (the accumulated cov_map_lidar composes them too:
  // the step errors are correlated). The REPORTED relative covariance
  // (OdometryResult::cov_prev_cur) is the covariance of the step the odometry outputs, with the
  // registration's error modelled as
  //   C_cal = rel_censi_scale^2 C_censi + rel_residual_scale^2 s2 H_map^-1
  //           + diag(st^2, st^2, (rel_vertical_factor st)^2, sr^2, sr^2, sr^2)
  //           + rel_innovation_scale^2 nu nu^T,
  //   st = rel_step_t_m + rel_step_t_per_m |t_step|,  sr = rel_step_r_rad + rel_step_r_per_rad
  //   |rot_step| (the output step), nu = registration minus constant-velocity prediction,
  // passed through the gain K of the fusion (Joseph form): (I-K) P (I-K)^T + K C_cal K^T
  // (motion_prior.h ReportedStepCovariance). What the terms stand for: Censi = the sensor
  // noise of the polar model (unscaled: the Monte Carlo check holds it); s2 H_map^-1 = the
  // a-posteriori least-squares covariance of the final solve, its variance factor estimated
  // from its residuals (unscaled: it is what carries misfit beyond the noise model on real
  // data); st = correspondence errors of the feature and map discretisation; sr = the
  // constant-velocity deskew of the sweep's rotation; the innovation term = error the
  // registration shows against the prediction and Censi cannot see (moving objects, slips; an
  // innovation-adaptive noise, Mehra, IEEE TAC 1970). The three free values (rel_step_t_m,
  // rel_step_r_per_rad, rel_innovation_scale) were fitted by tools/lidar/calibrate_rel_cov.py
  // (share of steps with the 6-dof NEES in the chi-square 95% band) on simulated .bin runs of
  // 5 scenarios x seeds 101-103, then validated on seeds 201-203, on the shipped files and on
  // the real hdl32 pair (docs/results/lidar.md "Session 6"); other sensors may need others.
  double rel_censi_scale = 1.0, rel_residual_scale = 1.0;  // [-]
  double rel_step_t_m = 0.0012, rel_step_t_per_m = 0.0;    // [m], [-]
  double rel_vertical_factor = 1.0;                        // [-]
  double rel_step_r_rad = 0.0, rel_step_r_per_rad = 0.34;  // [rad], [-]
  double rel_innovation_scale = 0.22;                      // [-]
  // Constant-velocity motion prior, fused with the registration (a Kalman update of T_prev_cur):
  // where the registration's information is below the prior's, the prior dominates, with its
  // covariance (that grows with each such scan). Prior noise per step: accelerations in the
  // sensor frame (x, y: accel_mps2; z: vert_accel; roll, pitch: tilt_accel; yaw: yaw_accel)
  // times dt^2.
  bool motion_prior = true;
  double prior_accel_mps2 = 3.0, prior_vert_accel_mps2 = 0.5;
  double prior_yaw_accel_radps2 = 1.0, prior_tilt_accel_radps2 = 0.3;
  // Degenerate scan: in some direction the registration's standard deviation exceeds
  // degenerate_sigma_m (translation) / degenerate_sigma_rad (rotation), measured in that metric
  // (Zhang et al. ICRA 2016's eigen-analysis, in physical units); or the registration disagrees
  // with the prediction beyond prior_gate_chi2 (6 dof): then the registration's covariance is
  // inflated along the disagreement until they agree at the gate (the prior carries it).
  double degenerate_sigma_m = 0.02, degenerate_sigma_rad = 2e-3;
  double prior_gate_chi2 = 27.86;  // chi-square 6 dof, 1 - 1e-4
  // First step without a velocity: the scan-to-scan registration also starts from these
  // translations along the sensor x and y axes [m] (0 = off) and keeps the one with most
  // matches; with first_step_free_space, the one with most matches of those that leave fewest
  // returns of static-class clusters in space the other sweep saw free
  // (DynamicFilter::CountInFreeSpace), and the refinements of the first step (deskew passes,
  // scan to map) are undone where they put significantly more there. A vehicle starting at
  // speed in traffic otherwise registers its first step on the cars (0 or 2 m instead of 1.2).
  double first_step_search_m = 3.0, first_step_search_step_m = 0.5;
  bool first_step_free_space = true;
  // Former drift model of the accumulated covariance (superseded by the step model above; off):
  // each step adds sigma_t = drift_k_t |t_step|, sigma_r = drift_k_r |rot| + drift_k_r_per_m |t|.
  bool drift_model = false;
  double drift_k_t = 0.02, drift_k_r = 0.02, drift_k_r_per_m = 4e-4;  // [-], [-], [rad/m]
  DynamicParams dynamic;
  // Fill OdometryResult::dynamic_points (per input point; for scoring against labels).
  bool report_dynamic_points = false;
  // Loop closure of the keyframes (off by default; loop.noise is taken from `noise`). After a
  // closure T_map_lidar jumps to the corrected pose; T_prev_cur stays the odometry step.
  bool loop_closure = false;
  LoopClosureParams loop;
};

}  // namespace p3::lidar
