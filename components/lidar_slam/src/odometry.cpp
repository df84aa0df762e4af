// LeGO-LOAM-class pipeline: projection, deskew, segmentation, features, scan-to-scan odometry,
// scan-to-map refinement against a local keyframe map, covariance (Algorithm 1 / Hessian).
#include "p3/lidar/odometry.h"

#include <malloc.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <map>

#include "p3/core/time.h"
#include "p3/lidar/covariance.h"
#include "p3/lidar/dynamic.h"
#include "p3/lidar/local_map.h"
#include "p3/lidar/loop_closure.h"
#include "p3/lidar/motion_prior.h"
#include "p3/lidar/preprocess.h"
#include "p3/lidar/registration.h"

namespace p3::lidar {
namespace {

// Stage times are CPU time of the calling thread [ms] (core::ThreadCpuMs).
struct CpuClock {
  static double now() { return core::ThreadCpuMs(); }
};

double Ms(double start_ms) { return CpuClock::now() - start_ms; }

struct Keyframe {
  Eigen::Isometry3d T_map_lidar;
  PointVec edges, surfs;  // map frame
  uint32_t id = 0;
};

double AngleOf(const Eigen::Isometry3d& T) { return Eigen::AngleAxisd(T.linear()).angle(); }

// Per-step drift noise of LidarParams (diagonal, covariance layout).
Matrix6d DriftNoise(const LidarParams& p, const Eigen::Isometry3d& T_step) {
  Matrix6d Q = Matrix6d::Zero();
  if (!p.drift_model) return Q;
  const double d = T_step.translation().norm(), a = AngleOf(T_step);
  const double st = p.drift_k_t * d, sr = p.drift_k_r * a + p.drift_k_r_per_m * d;
  Q.diagonal() << st * st, st * st, st * st, sr * sr, sr * sr, sr * sr;
  return Q;
}

// Correspondences whose point lies within 5 cm of its primitive at the solution.
int Inliers(const RegistrationResult& r) {
  int n = 0;
  for (const Correspondence& c : r.corr)
    n += (r.T_target_source * c.src - c.foot).squaredNorm() < 0.05 * 0.05;
  return n;
}

// The first step has no velocity: a vehicle already moving may be a metre or more from the
// identity guess, where the registration can settle half way or on the traffic. Starts along
// the sensor x and y axes (LidarParams::first_step_search_m) are tried. With
// first_step_free_space the candidates are judged by the static-class returns they put in free
// space (DynamicFilter::CountInFreeSpace): every candidate not significantly worse than the
// fewest (a Poisson difference of 2 sigma) is admissible, and of those the one with most inliers
// wins; without it, the one with most inliers of all.
RegistrationResult FirstStepSearch(
    FeatureRegistration* reg, const FeatureSet& f, const RegistrationOptions& o,
    const LidarParams& p, RegistrationResult from_prediction,
    const std::function<FreeSpaceCount(const Eigen::Isometry3d&)>& count_in_free_space) {
  if (!(p.first_step_search_m > 0) || !(p.first_step_search_step_m > 0)) return from_prediction;
  std::vector<RegistrationResult> all;
  if (from_prediction.ok) all.push_back(std::move(from_prediction));
  for (int axis = 0; axis < 2; ++axis)
    for (double d = p.first_step_search_step_m; d <= p.first_step_search_m + 1e-9;
         d += p.first_step_search_step_m)
      for (double sign : {1.0, -1.0}) {
        Eigen::Isometry3d guess = Eigen::Isometry3d::Identity();
        guess.translation()(axis) = sign * d;
        RegistrationResult r = reg->Run(f.sharp, f.flat, guess, o);
        if (r.ok) all.push_back(std::move(r));
      }
  if (all.empty()) return from_prediction;
  std::vector<double> free(all.size(), 0.0);
  double fewest = 0;
  if (p.first_step_free_space) {
    fewest = 1e300;
    for (size_t k = 0; k < all.size(); ++k) {
      const FreeSpaceCount n = count_in_free_space(all[k].T_target_source);
      free[k] = static_cast<double>(n.free);
      fewest = std::min(fewest, free[k]);
    }
  }
  size_t best = all.size();
  for (size_t k = 0; k < all.size(); ++k) {
    const bool admissible = free[k] - fewest <= 2.0 * std::sqrt(free[k] + fewest + 1.0);
    if (admissible && (best == all.size() || Inliers(all[k]) > Inliers(all[best]))) best = k;
  }
  return std::move(all[best]);
}

}  // namespace

struct LidarOdometry::State {
  LidarParams p;
  uint64_t seq = 0;
  bool initialized = false;
  core::GpsTime last_stamp;
  Eigen::Isometry3d T_map_last = Eigen::Isometry3d::Identity();
  Matrix6d cov_map_last = Matrix6d::Zero();
  Eigen::Isometry3d velocity = Eigen::Isometry3d::Identity();  // last T_prev_cur
  double velocity_dt = 0;
  Matrix6d velocity_cov = Matrix6d::Zero();  // its covariance (the prior's start)
  bool velocity_known = false;               // a registered step exists
  bool last_step_weak = false;               // the last step was degenerate or disagreed
  RegistrationTarget prev;                   // previous scan's less-sharp / less-flat features
  FeatureSet first_raw;                      // first scan, not deskewed yet (no motion known then)
  RangeImage first_img;                      // first scan and its labels (first_step_free_space)
  std::vector<int32_t> first_labels;
  std::deque<Keyframe> keyframes;
  uint32_t next_keyframe_id = 0;
  VoxelMap edge_voxels, surf_voxels;  // incremental local map (voxel leaf > 0)
  RegistrationTarget map;
  PointVec map_edges, map_surfs;
  FeatureRegistration odo_reg, map_reg;  // searches of this scan (memory kept across scans)
  std::map<std::string, uint64_t> counters;
  std::unique_ptr<LoopClosure> loops;                          // LidarParams::loop_closure
  Eigen::Isometry3d T_kf_cur = Eigen::Isometry3d::Identity();  // since the last keyframe
  Matrix6d cov_kf_cur = Matrix6d::Zero();
  int scans_since_map = 0;
  int keyframes_since_build = 0;
  DynamicFilter dynamic;  // earlier sweeps for the free-space test

  void Init(const LidarParams& params) {
    p = params;
    dynamic = DynamicFilter(p.dynamic);
    SetSearchRadii();
    if (!p.loop_closure) return;
    LoopClosureParams lp = p.loop;
    lp.noise = p.noise;
    loops = std::make_unique<LoopClosure>(lp);
  }
  void Count(const std::string& k, uint64_t n = 1) { counters[k] += n; }
  // KNN searches stop at the correspondence distance: the registration drops neighbourhoods
  // reaching beyond it anyway.
  void SetSearchRadii() {
    prev.edges.SetSearchRadius(p.odom_max_corr_dist_m);
    prev.surfs.SetSearchRadius(p.odom_max_corr_dist_m);
    map.edges.SetSearchRadius(p.max_corr_dist_m);
    map.surfs.SetSearchRadius(p.max_corr_dist_m);
  }
  RegistrationOptions Options(int iterations) const {
    RegistrationOptions o;
    o.max_iterations = iterations;
    o.reassociate_every = p.reassociate_every;
    o.max_corr_dist_m = p.max_corr_dist_m;
    o.huber_delta_m = p.huber_delta_m;
    o.max_residual_m = p.max_residual_m;
    o.min_correspondences = p.min_correspondences;
    o.degenerate_eigen = p.degenerate_eigen;
    o.reuse_match_dist_m = p.reuse_match_dist_m;
    return o;
  }
  bool Incremental() const { return p.map_edge_voxel_m > 0 && p.map_surf_voxel_m > 0; }
  void PushKeyframe(const Eigen::Isometry3d& T, const PointVec& edges, const PointVec& surfs);
  void RebuildMap();
  void BuildTarget();
  void AddKeyframe(const Eigen::Isometry3d& T, const FeatureSet& f);
  // Loop closure from the newest keyframe; on success moves the local keyframes and returns
  // the corrected pose of the newest one.
  bool CloseLoop(Eigen::Isometry3d* T_map_cur, double* correction_m, std::string* message);
  bool Reject(const LidarScan& scan, const ScanCounters& c, int rows_used, OdometryResult* r);
};

// Keyframe points are stored in the map frame (keyframe poses never change afterwards).
void LidarOdometry::State::PushKeyframe(const Eigen::Isometry3d& T, const PointVec& edges,
                                        const PointVec& surfs) {
  keyframes.push_back(
      {T, TransformedPoints(edges, T), TransformedPoints(surfs, T), next_keyframe_id++});
  if (Incremental()) {
    edge_voxels.Add(keyframes.back().id, keyframes.back().edges);
    surf_voxels.Add(keyframes.back().id, keyframes.back().surfs);
  }
}

// Map from scratch (all keyframes replaced, e.g. after deskewing the first sweep).
void LidarOdometry::State::RebuildMap() {
  edge_voxels = VoxelMap(p.map_edge_voxel_m);
  surf_voxels = VoxelMap(p.map_surf_voxel_m);
  if (Incremental())
    for (const Keyframe& k : keyframes) {
      edge_voxels.Add(k.id, k.edges);
      surf_voxels.Add(k.id, k.surfs);
    }
  BuildTarget();
}

void LidarOdometry::State::BuildTarget() {
  if (Incremental()) {
    map_edges = edge_voxels.Points();
    map_surfs = surf_voxels.Points();
  } else {
    PointVec e, s;
    for (const Keyframe& k : keyframes) {
      e.insert(e.end(), k.edges.begin(), k.edges.end());
      s.insert(s.end(), k.surfs.begin(), k.surfs.end());
    }
    map_edges = VoxelDownsample(e, p.map_edge_voxel_m);
    map_surfs = VoxelDownsample(s, p.map_surf_voxel_m);
  }
  map.Build(map_edges, map_surfs);
}

// The new keyframe's returns enter the voxel map, the dropped keyframe's leave it; only the
// voxels they touch are recomputed (same map as VoxelDownsample of all live keyframes).
void LidarOdometry::State::AddKeyframe(const Eigen::Isometry3d& T, const FeatureSet& f) {
  PushKeyframe(T, f.less_sharp, f.less_flat);
  while (static_cast<int>(keyframes.size()) > std::max(1, p.map_keyframes)) {
    const Keyframe& old = keyframes.front();
    if (Incremental()) {
      edge_voxels.DropBefore(old.id + 1, old.edges);
      surf_voxels.DropBefore(old.id + 1, old.surfs);
    }
    keyframes.pop_front();
  }
  Count("keyframes");
  // The voxel map takes every keyframe; the search trees follow every map_rebuild_keyframes.
  if (++keyframes_since_build >= std::max(1, p.map_rebuild_keyframes) || map.surfs.size() == 0) {
    keyframes_since_build = 0;
    BuildTarget();
  }
  if (loops) loops->Add(T, cov_kf_cur, f.less_sharp, f.less_flat);
  T_kf_cur = Eigen::Isometry3d::Identity();
  cov_kf_cur = Matrix6d::Zero();
}

bool LidarOdometry::State::CloseLoop(Eigen::Isometry3d* T_map_cur, double* correction_m,
                                     std::string* message) {
  if (!loops) return false;
  const LoopAttempt a = loops->TryClose();
  if (a.tried) Count(a.accepted ? "loops_closed" : "loops_rejected");
  if (a.tried) {
    char m[200];
    std::snprintf(m, sizeof m, "loop keyframe %d -> %d %s: RMS %.3f m, %.0f%% matched%s%s", a.from,
                  a.to, a.accepted ? "closed" : "rejected", a.rms_m, 100 * a.match_fraction,
                  a.reason.empty() ? "" : "; ", a.reason.c_str());
    *message = m;
  }
  if (!a.accepted) return false;
  // The local keyframes are the newest ones of the loop-closure graph.
  const int first = loops->size() - static_cast<int>(keyframes.size());
  for (size_t j = 0; j < keyframes.size(); ++j) {
    Keyframe& k = keyframes[j];
    const Eigen::Isometry3d& T_new = loops->pose(first + static_cast<int>(j));
    const Eigen::Isometry3d move = T_new * k.T_map_lidar.inverse();
    k.edges = TransformedPoints(k.edges, move);
    k.surfs = TransformedPoints(k.surfs, move);
    k.T_map_lidar = T_new;
  }
  RebuildMap();
  *T_map_cur = keyframes.back().T_map_lidar;
  *correction_m = a.correction_m;
  return true;
}

bool LidarOdometry::State::Reject(const LidarScan& scan, const ScanCounters& c, int rows_used,
                                  OdometryResult* r) {
  if (rows_used == 1) {
    r->status = ScanStatus::kSingleRing;
    r->message = "all returns on one ring: no 3D structure";
  } else if (static_cast<int>(c.projected_points) < p.min_valid_points) {
    r->status = ScanStatus::kTooFewPoints;
    r->message = std::to_string(c.projected_points) + " valid points of " +
                 std::to_string(scan.points.size()) + " (" + std::to_string(c.nonfinite_points) +
                 " NaN/inf, " + std::to_string(c.out_of_range_points) + " out of range)";
  } else {
    return false;
  }
  return true;
}

void KeepScanBuffersInHeap() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // glibc mallopt(3): no mmap below 256 MB
  mallopt(M_TRIM_THRESHOLD, 512 << 20);  // ... and no trimming of the heap top below 512 MB
}

LidarOdometry::LidarOdometry(const LidarParams& params) : s_(std::make_unique<State>()) {
  s_->Init(params);
}
LidarOdometry::~LidarOdometry() = default;
const LidarParams& LidarOdometry::params() const { return s_->p; }
void LidarOdometry::Reset() {
  const LidarParams p = s_->p;
  s_ = std::make_unique<State>();
  s_->Init(p);
}

std::vector<std::pair<std::string, uint64_t>> LidarOdometry::Counters() const {
  return {s_->counters.begin(), s_->counters.end()};
}

std::vector<Eigen::Vector3f> LidarOdometry::MapPoints(double voxel_m) const {
  PointVec all = s_->map_surfs;
  all.insert(all.end(), s_->map_edges.begin(), s_->map_edges.end());
  return VoxelDownsample(all, voxel_m);
}

OdometryResult LidarOdometry::Process(const LidarScan& scan) {
  State& S = *s_;
  const LidarParams& p = S.p;
  const auto t_total = CpuClock::now();
  OdometryResult r;
  r.seq = S.seq++;
  r.stamp = scan.stamp;
  r.prev_stamp = S.last_stamp;
  r.T_map_lidar = S.T_map_last;
  r.cov_map_lidar = S.cov_map_last;
  S.Count("scans_received");
  auto finish = [&](ScanStatus st) {
    r.status = st;
    r.times.total_ms = Ms(t_total);
    S.Count(std::string("status_") + ToString(st));
    S.Count("nonfinite_points", r.counters.nonfinite_points);
    S.Count("out_of_range_points", r.counters.out_of_range_points);
    S.Count("small_cluster_points", r.counters.small_cluster_points);
    return r;
  };
  r.counters.input_points = scan.points.size();
  if (scan.points.empty()) {
    r.message = "empty cloud";
    return finish(ScanStatus::kEmptyCloud);
  }
  const double dt = S.initialized ? scan.stamp - S.last_stamp : 0.0;
  if (S.initialized && dt == 0.0) {
    r.message = "stamp equal to the previous scan's (" + core::FormatGpsTime(scan.stamp, 6) + ")";
    return finish(ScanStatus::kRepeatedTimestamp);
  }
  if (S.initialized && dt < 0.0) {
    r.message = "stamp " + std::to_string(-dt) + " s before the previous scan's";
    return finish(ScanStatus::kTimeWentBackwards);
  }
  // Range image.
  auto t0 = CpuClock::now();
  RangeImage img = ProjectScan(scan, p, &r.counters);
  int rows_used = 0;
  for (int row = 0; row < img.rows; ++row)
    for (int col = 0; col < img.cols; ++col)
      if (img.range[img.idx(row, col)] >= 0) {
        ++rows_used;
        break;
      }
  r.times.project_ms = Ms(t0);
  if (S.Reject(scan, r.counters, rows_used, &r)) return finish(r.status);
  // Constant-velocity prediction of this interval, used for deskew and as initial guess.
  Eigen::Isometry3d pred = Eigen::Isometry3d::Identity();
  if (S.initialized && S.velocity_dt > 0) {
    const double f = std::clamp(dt / S.velocity_dt, 0.0, 3.0);
    pred.linear() = ExpSO3(f * LogSO3(S.velocity.linear()));
    pred.translation() = f * S.velocity.translation();
  }
  t0 = CpuClock::now();
  std::vector<int32_t> labels = SegmentGround(img, p, &r.counters);
  r.times.ground_ms = Ms(t0);
  t0 = CpuClock::now();
  SegmentClusters(img, p, &labels, &r.counters);
  r.times.segment_ms = Ms(t0);
  // Moving objects: clusters in space that earlier sweeps saw free (at the predicted pose).
  t0 = CpuClock::now();
  std::vector<uint8_t> moving_cells;
  // Not before a first step is registered (no prediction), nor after a weak or inconsistent
  // step: the prediction (and the earlier poses) may then be off by more than any margin, and
  // rejecting static clusters would remove what is left.
  const bool motion_known = S.initialized && S.velocity_known;
  const double step_sigma =
      motion_known ? std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(
                                                 S.velocity_cov.topLeftCorner<3, 3>())
                                                 .eigenvalues()(2)))
                   : 0.0;
  if (motion_known && (!S.last_step_weak || step_sigma < p.dynamic.after_weak_max_sigma_m)) {
    S.dynamic.Detect(img, S.T_map_last * pred, pred, dt, step_sigma, &labels, &moving_cells,
                     &r.counters);
  } else if (S.initialized) {
    S.Count("dynamic_test_skipped_weak_step");
  }
  if (!S.velocity_known && p.dynamic.set_aside_at_start) {
    // No motion known yet: no earlier sweep can tell moving clusters from static ones.
    S.Count("set_aside_at_start_points", S.dynamic.SetAsideCandidates(img, &labels, &moving_cells));
  }
  if (p.report_dynamic_points) {
    r.dynamic_points.assign(scan.points.size(), kPointUnused);
    for (size_t i = 0; i < scan.points.size(); ++i) {
      const int32_t k = img.cell_of_point[i];
      if (k < 0) continue;
      if (!moving_cells.empty() && moving_cells[k])
        r.dynamic_points[i] = kPointMoving;
      else if (labels[k] == kLabelGround || labels[k] >= 3)
        r.dynamic_points[i] = kPointUsed;
    }
  }
  r.times.dynamic_ms = Ms(t0);
  t0 = CpuClock::now();
  const FeatureSet raw = ExtractFeatures(img, labels, p, &r.counters);
  r.times.features_ms = Ms(t0);
  const bool timed = scan.has_time || p.azimuth_time;
  const bool skew = p.deskew && timed && S.initialized;
  t0 = CpuClock::now();
  FeatureSet f = skew ? DeskewFeatures(raw, pred, dt) : raw;
  r.times.deskew_ms = Ms(t0);
  if (static_cast<int>(f.flat.size() + f.sharp.size()) < p.min_correspondences) {
    r.message = std::to_string(f.sharp.size()) + " edge and " + std::to_string(f.flat.size()) +
                " planar features";
    return finish(ScanStatus::kTooFewFeatures);
  }
  if (!S.initialized) {
    S.initialized = true;
    S.last_stamp = scan.stamp;
    S.cov_map_last = MakeWellFormed(Matrix6d::Zero(), p.cov_floor_m2, p.cov_floor_rad2);
    S.prev.Build(f.less_sharp, f.less_flat);
    if (p.deskew && timed) S.first_raw = raw;
    if (p.first_step_free_space) S.first_img = img, S.first_labels = labels;
    t0 = CpuClock::now();
    S.AddKeyframe(Eigen::Isometry3d::Identity(), f);
    S.dynamic.AddReference(img, Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity(),
                           scan.scan_period_s);
    r.times.mapping_ms = Ms(t0);
    r.pose_valid = true;
    r.is_keyframe = true;
    r.cov_map_lidar = S.cov_map_last;
    r.cov_prev_cur = r.cov_prev_cur_svd = r.cov_prev_cur_hessian = S.cov_map_last;
    r.cov_prev_cur_weighting = S.cov_map_last;
    r.prev_stamp = scan.stamp;
    return finish(ScanStatus::kInitialized);
  }
  ScanStatus status = ScanStatus::kOk;
  // Scan-to-scan odometry.
  t0 = CpuClock::now();
  RegistrationOptions oo = S.Options(p.odom_max_iterations);
  oo.max_corr_dist_m = p.odom_max_corr_dist_m;
  // With deskew a refinement or a separate final association follows, so the first solves skip
  // their final association (the same correspondences at the same pose).
  RegistrationOptions first_oo = oo;
  first_oo.final_association = !skew;
  FeatureRegistration& odo_reg = S.odo_reg;
  odo_reg.SetTarget(S.prev);
  RegistrationResult odo = odo_reg.Run(f.sharp, f.flat, pred, first_oo);
  // First step judged by free space (first_step_free_space): a later solve that puts
  // significantly more static-class returns into free space than the chosen motion is undone.
  const bool judge_first = !S.velocity_known && p.first_step_free_space;
  auto count = [&](const Eigen::Isometry3d& T) {
    return S.dynamic.CountInFreeSpace(S.first_img, S.first_labels, img, labels, T, dt);
  };
  auto worse = [&](const Eigen::Isometry3d& T, const Eigen::Isometry3d& than) {
    const double a = static_cast<double>(count(T).free), b = static_cast<double>(count(than).free);
    return a - b > 2.0 * std::sqrt(a + b + 1.0);
  };
  // The correspondences at T without moving (a refinement undone).
  auto associate_at = [&](const Eigen::Isometry3d& T, RegistrationOptions o) {
    o.max_iterations = 0;
    o.final_association = true;
    S.Count("first_step_refinement_undone");
    return odo_reg.Run(f.sharp, f.flat, T, o);
  };
  if (!S.velocity_known) odo = FirstStepSearch(&odo_reg, f, first_oo, p, std::move(odo), count);
  const Eigen::Isometry3d T_first_choice = odo.T_target_source;
  if (skew && odo.ok && !S.first_raw.less_flat.empty()) {
    // Second scan: both sweeps can now be deskewed with the first motion estimate (two passes;
    // up to 6 until the motion settled changed no simulated start and cost the hdl32 pair
    // 0.07 deg, docs/results/lidar.md).
    for (int pass = 0; pass < 2 && odo.ok; ++pass) {
      const Eigen::Isometry3d T = odo.T_target_source;
      const FeatureSet first = DeskewFeatures(S.first_raw, T, dt);
      S.prev.Build(first.less_sharp, first.less_flat);
      odo_reg.SetTarget(S.prev);  // new target
      S.keyframes.clear();
      S.PushKeyframe(Eigen::Isometry3d::Identity(), first.less_sharp, first.less_flat);
      f = DeskewFeatures(raw, T, dt);
      RegistrationResult next = odo_reg.Run(f.sharp, f.flat, T, first_oo);
      if (judge_first && next.ok && worse(next.T_target_source, T_first_choice)) {
        odo = associate_at(T, first_oo);
        break;
      }
      odo = std::move(next);
    }
    S.RebuildMap();
    S.first_raw = FeatureSet();
  }
  if (skew) {
    // The prediction deskewed the sweep; deskew again with the estimate and refine (LOAM's
    // TransformToStart with the current transform). The searches of the first solve are reused
    // for the points that stayed where they were searched.
    const Vector6d change = PoseError(odo.T_target_source, pred);
    if (odo.ok && (change.head<3>().norm() > 0.01 || change.tail<3>().norm() > 1e-3)) {
      const Eigen::Isometry3d T = odo.T_target_source;
      f = DeskewFeatures(raw, T, dt);
      odo = odo_reg.Run(f.sharp, f.flat, T, oo);
      if (judge_first && odo.ok && worse(odo.T_target_source, T_first_choice))
        odo = associate_at(T, oo);
    } else {  // final association only (zero iterations)
      const int iterations = odo.iterations;
      RegistrationOptions final_oo = oo;
      final_oo.max_iterations = 0;
      odo = odo_reg.Run(f.sharp, f.flat, odo.T_target_source, final_oo);
      odo.iterations = iterations;
    }
  }
  r.times.odometry_ms = Ms(t0);
  r.counters.odom_correspondences = odo.corr.size();
  r.counters.odom_iterations = odo.iterations;
  Eigen::Isometry3d T_prev_cur = odo.ok ? odo.T_target_source : pred;
  if (!odo.ok) status = ScanStatus::kRegistrationFailed;
  // Scan-to-map refinement.
  Eigen::Isometry3d T_map_cur = S.T_map_last * T_prev_cur;
  Matrix6d H_final = odo.ok ? odo.JtWJ : Matrix6d::Zero();  // information of the final solve
  double s2_final = odo.ok ? odo.rms_m * odo.rms_m : 0.0;
  t0 = CpuClock::now();
  // LeGO-LOAM's mapping interval: between map updates the pose follows the odometry, and
  // keyframes are taken on mapped scans only.
  const bool map_now = p.mapping && ++S.scans_since_map >= std::max(1, p.map_every_scans);
  if (map_now) {
    S.scans_since_map = 0;
    const PointVec me = VoxelDownsample(f.less_sharp, p.map_edge_voxel_m);
    const PointVec ms = VoxelDownsample(f.less_flat, p.map_source_surf_voxel_m);
    RegistrationOptions mo = S.Options(p.map_max_iterations);
    mo.reassociate_every = p.map_reassociate_every;
    mo.final_association = false;  // map correspondences feed no covariance
    mo.keep_correspondences = false;
    mo.converge_dt_m = p.map_converge_dt_m;
    mo.converge_dr_rad = p.map_converge_dr_rad;
    S.map_reg.SetTarget(S.map);  // new source points
    const RegistrationResult map = S.map_reg.Run(me, ms, T_map_cur, mo);
    r.counters.map_correspondences = map.num_correspondences;
    r.counters.map_iterations = map.iterations;
    const bool map_undone =
        judge_first && map.ok &&
        worse(S.T_map_last.inverse() * map.T_target_source, S.T_map_last.inverse() * T_map_cur);
    if (map_undone) S.Count("first_step_map_solve_undone");

    if (map.ok && !map_undone) {
      T_map_cur = map.T_target_source;
      status = map.degenerate ? ScanStatus::kDegenerate : ScanStatus::kOk;
      H_final = map.JtWJ;
      s2_final = map.rms_m * map.rms_m;
    } else if (status == ScanStatus::kOk && odo.degenerate) {
      status = ScanStatus::kDegenerate;
    }
  } else if (status == ScanStatus::kOk && odo.degenerate) {
    status = ScanStatus::kDegenerate;
  }
  r.times.mapping_ms = Ms(t0);
  T_prev_cur = S.T_map_last.inverse() * T_map_cur;
  // Relative covariance from the odometry correspondences (Algorithm 1 and Censi), then the
  // calibrated registration covariance and the motion prior (motion_prior.h).
  t0 = CpuClock::now();
  bool svd_ok = false;
  r.cov_prev_cur_svd = MakeWellFormed(SvdCovarianceFromCorrespondences(odo.corr, p.noise, &svd_ok),
                                      p.cov_floor_m2, p.cov_floor_rad2);
  r.cov_prev_cur_hessian = MakeWellFormed(HessianCovariance(odo.corr, odo.T_target_source, p.noise),
                                          p.cov_floor_m2, p.cov_floor_rad2);
  if (!svd_ok) S.Count("svd_covariance_undefined");
  const Matrix6d& cov_raw = (p.covariance == CovarianceMethod::kSvdJacobian && svd_ok)
                                ? r.cov_prev_cur_svd
                                : r.cov_prev_cur_hessian;
  const bool registered = odo.ok || !H_final.isZero();
  const Matrix6d censi = odo.ok ? cov_raw : Matrix6d(Matrix6d::Zero());
  Matrix6d cov_reg = registered ? RegistrationCovariance(p, censi, H_final, s2_final, T_prev_cur)
                                : Matrix6d(Matrix6d::Identity() * 1e4);  // no information
  cov_reg = MakeWellFormed(cov_reg, p.cov_floor_m2, p.cov_floor_rad2);
  r.T_prev_cur_registration = T_prev_cur;
  r.cov_prev_cur_registration = cov_reg;
  CovarianceTerms& terms = r.cov_terms;
  terms.registered = registered;
  terms.censi = censi;
  if (s2_final > 0 && H_final.allFinite() && !H_final.isZero())
    terms.map = s2_final * SafeInverse(H_final);
  Matrix6d cov_step = cov_reg;
  if (registered) {
    const Degeneracy dg = WeakDirections(cov_reg, p);
    r.degenerate_dims = dg.dims;
    r.info_ratio = dg.ratio;
    r.weakest_direction = dg.weakest;
  }
  if (p.motion_prior && S.velocity_known && S.velocity_dt > 0) {
    const double fs = std::clamp(dt / S.velocity_dt, 0.0, 3.0);
    const Matrix6d P = fs * fs * S.velocity_cov + MotionPriorNoise(p, dt);
    const PriorFusion fu = FuseMotionPrior(pred, P, T_prev_cur, cov_reg, p);
    terms.fused = true;
    terms.prior = P;
    terms.innovation = PoseError(T_prev_cur, pred);
    r.innovation_chi2 = fu.chi2;
    if (fu.disagrees) S.Count("prior_disagreements");
    T_prev_cur = fu.T;
    cov_step = fu.cov;
    terms.gain = fu.gain;
    T_map_cur = S.T_map_last * T_prev_cur;
    if (status == ScanStatus::kOk || status == ScanStatus::kDegenerate)
      status = (r.degenerate_dims > 0 || fu.disagrees) ? ScanStatus::kDegenerate : ScanStatus::kOk;
  } else if (!registered) {
    T_prev_cur = pred;
    T_map_cur = S.T_map_last * T_prev_cur;
  } else if (status == ScanStatus::kOk && r.degenerate_dims > 0) {
    status = ScanStatus::kDegenerate;
  }
  if (skew) f = DeskewFeatures(raw, T_prev_cur, dt);  // final motion for map and next scan
  // The weighting covariance of the step (the prior of the next step, the moving-object margin,
  // the loop-closure edges: unchanged by the calibration, so are the poses) and the reported
  // one (calibrated per step, motion_prior.h ReportedStepCovariance). The accumulated
  // covariance keeps composing the weighting one: the step errors are correlated (scan-to-map),
  // and composing the calibrated steps as independent under-states the accumulated error
  // (first-pose-aligned position NEES 9.5-12 instead of 3 on the simulator,
  // docs/results/lidar.md "Session 6").
  const Matrix6d cov_weighting = MakeWellFormed(cov_step, p.cov_floor_m2, p.cov_floor_rad2);
  terms.step_m = T_prev_cur.translation().norm();
  terms.step_rad = AngleOf(T_prev_cur);
  r.cov_prev_cur =
      MakeWellFormed(ReportedStepCovariance(p, terms), p.cov_floor_m2, p.cov_floor_rad2);
  r.cov_prev_cur_weighting = cov_weighting;
  const Matrix6d cov_map =
      MakeWellFormed(ComposeCovariance(S.T_map_last, S.cov_map_last, T_prev_cur,
                                       cov_weighting + DriftNoise(p, T_prev_cur)),
                     p.cov_floor_m2, p.cov_floor_rad2);
  S.cov_kf_cur = ComposeCovariance(S.T_kf_cur, S.cov_kf_cur, T_prev_cur,
                                   cov_weighting + DriftNoise(p, T_prev_cur));
  S.T_kf_cur = S.T_kf_cur * T_prev_cur;
  r.times.covariance_ms = Ms(t0);
  // Keyframe selection (distance or angle from the last keyframe).
  t0 = CpuClock::now();
  const Eigen::Isometry3d from_kf = S.keyframes.back().T_map_lidar.inverse() * T_map_cur;
  if ((map_now || !p.mapping) && (from_kf.translation().norm() >= p.keyframe_dist_m ||
                                  AngleOf(from_kf) >= p.keyframe_angle_deg * M_PI / 180.0)) {
    S.AddKeyframe(T_map_cur, f);
    r.is_keyframe = true;
    r.loop_closed = S.CloseLoop(&T_map_cur, &r.loop_correction_m, &r.loop_message);
    if (r.loop_closed) S.dynamic.Reset();  // the earlier sweeps' poses are in the old frame
  }
  S.dynamic.AddReference(img, T_map_cur, T_prev_cur, dt);
  r.times.mapping_ms += Ms(t0);
  S.prev.Build(f.less_sharp, f.less_flat);
  S.velocity = T_prev_cur;
  S.velocity_dt = dt;
  S.velocity_cov = cov_weighting;
  S.velocity_known = true;
  S.first_img = RangeImage();
  S.first_labels.clear();
  S.last_step_weak = status == ScanStatus::kDegenerate || status == ScanStatus::kRegistrationFailed;
  S.T_map_last = T_map_cur;
  S.cov_map_last = cov_map;
  S.last_stamp = scan.stamp;
  r.T_map_lidar = T_map_cur;
  r.cov_map_lidar = cov_map;
  r.T_prev_cur = T_prev_cur;
  r.pose_valid = true;
  return finish(status);
}

}  // namespace p3::lidar
