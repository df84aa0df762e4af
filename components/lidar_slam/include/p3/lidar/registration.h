// Feature registration: point-to-line (edges) and point-to-plane (planar points), solved by
// damped Gauss-Newton on SE(3) with Huber weights. State increment = the covariance layout of
// docs/DEVELOPING.md: t = t_hat + dt, R = Exp(dr) R_hat.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "p3/lidar/kdtree.h"
#include "p3/lidar/params.h"
#include "p3/lidar/types.h"

namespace p3::lidar {

// Edge and planar points of the target, each with a KD-tree.
struct RegistrationTarget {
  KdTree3f edges, surfs;
  void Build(const std::vector<Eigen::Vector3f>& edge_pts,
             const std::vector<Eigen::Vector3f>& surf_pts);
};

// Target returns a plane or line is fitted to (LOAM: 5 nearest neighbours).
constexpr int kFitNeighbours = 5;

// One target return of a fitted primitive: its index in the target tree (edges and planar
// points are separate trees, see Correspondence::is_plane), its position (target frame), and
// the derivative of the correspondence's residual with respect to it (rows as the residual:
// plane row 0 only; through the centroid and the PCA normal/direction, first order).
struct TargetReturn {
  uint32_t index = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Matrix3d dr_db = Eigen::Matrix3d::Zero();
};

// One final correspondence. src in the source frame; foot = closest point of the target line
// or plane (target frame) at the final pose; nearest = the nearest target return.
struct Correspondence {
  Eigen::Vector3d src, foot, nearest;
  Eigen::Vector3d n;  // plane normal, or unused for a line
  Eigen::Vector3d d;  // line direction, or unused for a plane
  bool is_plane = true;
  double weight = 1.0;  // Huber weight at the solution
  // Variance of the fitted primitive at the foot, in units of one target return's variance
  // across it: 1/k + x^T S^-1 x (least-squares plane/line through k returns, x = foot offset
  // from their centroid in the primitive, S = scatter of the returns in the primitive).
  double fit_factor = 1.0;
  TargetReturn fit[kFitNeighbours];  // the returns the primitive is fitted to
};

struct RegistrationOptions {
  int max_iterations = 10;
  int reassociate_every = 2;
  double max_corr_dist_m = 1.0;
  double huber_delta_m = 0.1;
  // After the first association, matches with |residual| above this are dropped (a point
  // near a wall base matched to the wall, a pole matched to the facade behind it).
  double max_residual_m = 0.3;
  // With the gate on, matches whose |residual| exceeds this many predicted standard deviations
  // (source return and fitted target primitive, polar model `noise`) are dropped too: a wall
  // return a few cm above the ground matched to the ground plane is no noise and biases the
  // pose (0 = off).
  double max_residual_sigma = 0;
  PolarNoise noise;
  // With source normals given: a plane match whose normal differs from the source return's
  // own surface normal by more than this is dropped (a return on one face of a box matched to
  // a plane fitted across the corner). Radians; 0 = off.
  double max_normal_angle_rad = 0;
  int min_correspondences = 50;
  double degenerate_eigen = 10.0;
  double converge_dt_m = 1e-4, converge_dr_rad = 1e-5;
  bool final_association = true;     // re-associate at the solution (for the covariances)
  bool keep_correspondences = true;  // fill RegistrationResult::corr (false: count only)
  // A source point keeps its last nearest-neighbour search's fitted primitive (the gates are
  // re-applied) while its transformed position stays within half the gap between that
  // search's 5th and 6th neighbour distances (the 5 nearest cannot have changed), or, when it
  // found no 5 neighbours within max_corr_dist_m, within this distance.
  double reuse_match_dist_m = 0.01;
};

struct RegistrationResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool ok = false;  // enough correspondences and a finite solution
  bool converged = false;
  bool degenerate = false;  // smallest eigenvalue of J^T W J under degenerate_eigen
  int iterations = 0;
  double min_eigen = 0, rms_m = 0;
  Matrix6d JtWJ = Matrix6d::Zero();  // normal-equation matrix at the solution
  int num_correspondences = 0;       // final matches (corr.size() when kept)
  std::vector<Correspondence> corr;
};

RegistrationResult RegisterFeatures(const std::vector<Eigen::Vector3f>& src_edges,
                                    const std::vector<Eigen::Vector3f>& src_surfs,
                                    const RegistrationTarget& target,
                                    const Eigen::Isometry3d& guess, const RegistrationOptions& opt);

// Registrations of one source layout (same points, e.g. deskewed again, in the same order)
// against one target: each point's nearest-neighbour search and fitted primitive is reused
// by a later call while its transformed position stays within reuse_match_dist_m of where it
// was searched (as within one registration). The target must stay alive and unchanged until
// the next SetTarget. Kept across scans, the object keeps its memory (no per-scan allocation).
struct SearchCache;
class FeatureRegistration {
 public:
  FeatureRegistration();
  explicit FeatureRegistration(const RegistrationTarget& target);
  ~FeatureRegistration();
  // New target, or new source points: forgets every search.
  void SetTarget(const RegistrationTarget& target);
  FeatureRegistration(const FeatureRegistration&) = delete;
  FeatureRegistration& operator=(const FeatureRegistration&) = delete;
  // Empty result (ok false) without a target.
  RegistrationResult Run(const std::vector<Eigen::Vector3f>& src_edges,
                         const std::vector<Eigen::Vector3f>& src_surfs,
                         const Eigen::Isometry3d& guess, const RegistrationOptions& opt);

 private:
  const RegistrationTarget* target_ = nullptr;
  std::unique_ptr<SearchCache> cache_;
};

// Point-to-plane ICP against an unstructured cloud (planes from 5 nearest neighbours); used by
// tests and the Monte Carlo check. Equivalent to RegisterFeatures with no edges.
// src_normals (optional, one unit normal per source point, source frame) enable
// max_normal_angle_rad.
RegistrationResult RegisterPointToPlane(const std::vector<Eigen::Vector3f>& src,
                                        const KdTree3f& target, const Eigen::Isometry3d& guess,
                                        const RegistrationOptions& opt,
                                        const std::vector<Eigen::Vector3f>* src_normals = nullptr);

}  // namespace p3::lidar
