// Moving-object rejection by visibility against earlier sweeps (the free-space test of
// removert / ERASOR-class methods, on range images), decided per cluster of the segmentation.
// A return of the current sweep that lies closer than what all four surrounding rays of an
// earlier sweep hit lies in space that sweep saw free: it was not there then. Static returns lie
// on (or, newly seen, behind) what earlier sweeps saw; never in front. Each earlier ray is cast
// from the sensor pose at its firing time (the sweep's constant-velocity motion), and the
// current return is placed by the predicted pose, so nothing needs the registration.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <vector>

#include "p3/lidar/params.h"
#include "p3/lidar/preprocess.h"
#include "p3/lidar/types.h"

namespace p3::lidar {

// Pose of the sensor at a fraction s in [0, 2] of a sweep interval relative to the sweep start
// (constant velocity: Exp(s Log(T_interval)), translation s t), tabulated in kSteps.
class SweepMotion {
 public:
  static constexpr int kSteps = 64;
  SweepMotion() = default;
  explicit SweepMotion(const Eigen::Isometry3d& T_interval);
  // T_start_fire at s = time / dt.
  const Eigen::Matrix3f& R(float s) const { return R_[Index(s)]; }
  const Eigen::Vector3f& t(float s) const { return t_[Index(s)]; }

 private:
  static int Index(float s) {
    return std::clamp(static_cast<int>(s * (kSteps / 2) + 0.5f), 0, kSteps);
  }
  Eigen::Matrix3f R_[kSteps + 1];
  Eigen::Vector3f t_[kSteps + 1];
};

struct FreeSpaceCount {
  uint64_t tested = 0, free = 0;  // returns tested, of them in free space (tested 0: no answer)
};

class DynamicFilter {
 public:
  explicit DynamicFilter(const DynamicParams& p = {}) : p_(p) {}
  void Reset() { refs_.clear(); }
  // Keeps a processed sweep as a reference: its image, its start pose in the map frame and its
  // motion over the interval dt_s (the T_prev_cur it was deskewed with).
  void AddReference(const RangeImage& img, const Eigen::Isometry3d& T_map_start,
                    const Eigen::Isometry3d& T_interval, double dt_s);
  // Marks the cells of moving clusters: *dynamic (per cell, 1 = moving) and their labels set to
  // kLabelClutter (no features, not in the map). T_map_start / T_interval: the prediction;
  // step_sigma_m: 1-sigma position error of one step (the margin grows by 3 sigma sqrt(lag)).
  void Detect(const RangeImage& img, const Eigen::Isometry3d& T_map_start,
              const Eigen::Isometry3d& T_interval, double dt_s, double step_sigma_m,
              std::vector<int32_t>* labels, std::vector<uint8_t>* dynamic, ScanCounters* c) const;
  // Before any motion is known (no earlier sweep to test against): every vehicle-sized cluster
  // is set aside (labels kLabelClutter, *dynamic 1) so that cars driving along cannot pin the
  // first steps at their speed. Returns the cells set aside.
  uint64_t SetAsideCandidates(const RangeImage& img, std::vector<int32_t>* labels,
                              std::vector<uint8_t>* dynamic) const;
  // Two sweeps in a row with no motion known: how many returns of their static-class clusters
  // (labels >= 3, not vehicle-sized, within max_range_m: facades, tall poles and trees) lie in
  // space the other sweep saw free if the second started T_first_second after the first, both
  // moving at that constant velocity. A hypothesis test of that motion where the traffic cannot
  // vote: a static world leaves none in free space; a motion locked onto traffic moves it there
  // (too short: what lies ahead, into the first sweep's free space; too long: into the second's).
  FreeSpaceCount CountInFreeSpace(const RangeImage& first, const std::vector<int32_t>& first_labels,
                                  const RangeImage& second,
                                  const std::vector<int32_t>& second_labels,
                                  const Eigen::Isometry3d& T_first_second, double dt_s) const;

 private:
  struct Ref {
    int rows = 0, cols = 0;
    std::vector<float> range;     // rows * cols, < 0 empty
    std::vector<float> col_s;     // firing time of each column / dt
    std::vector<float> tan_elev;  // tan of each ring's elevation, ascending
    Eigen::Isometry3f T_start_map;
    SweepMotion motion;
    float dt_s = 0.1f;
  };
  // What ref saw of q (map frame): kFree when q lies in front of every ray around its
  // direction, kSeen when one of them ends at q within the margin, else kUnknown (occluded
  // then, an empty ray, outside the field of view).
  enum class Seen { kUnknown, kFree, kSeen };
  // Cluster id -> 1 when vehicle-sized (a candidate of the test), from the cells' extents.
  std::vector<uint8_t> Candidates(const RangeImage& img, const std::vector<int32_t>& L) const;
  Seen Classify(const Ref& ref, const Eigen::Vector3f& q_map, float margin_m) const;
  static bool MakeRef(const RangeImage& img, const Eigen::Isometry3d& T_map_start,
                      const Eigen::Isometry3d& T_interval, double dt_s, Ref* out);
  // Adds to *tested / *free the static-class returns of img (placed by its start pose and
  // motion) and those of them that ref saw free.
  void CountFree(const Ref& ref, const RangeImage& img, const std::vector<int32_t>& labels,
                 const Eigen::Isometry3d& T_map_start, const Eigen::Isometry3d& T_interval,
                 double dt_s, uint64_t* tested, uint64_t* free) const;
  DynamicParams p_;
  std::deque<Ref> refs_;  // newest first
};

}  // namespace p3::lidar
