// Names of statuses, counters and stages (for ComponentStatus and the timing CSV).
#include "p3/lidar/types.h"

namespace p3::lidar {

const char* ToString(ScanStatus s) {
  switch (s) {
    case ScanStatus::kOk:
      return "ok";
    case ScanStatus::kInitialized:
      return "initialized";
    case ScanStatus::kEmptyCloud:
      return "empty_cloud";
    case ScanStatus::kTooFewPoints:
      return "too_few_points";
    case ScanStatus::kRepeatedTimestamp:
      return "repeated_timestamp";
    case ScanStatus::kTimeWentBackwards:
      return "time_went_backwards";
    case ScanStatus::kSingleRing:
      return "single_ring";
    case ScanStatus::kTooFewFeatures:
      return "too_few_features";
    case ScanStatus::kDegenerate:
      return "degenerate";
    case ScanStatus::kRegistrationFailed:
      return "registration_failed";
  }
  return "unknown";
}

std::vector<std::pair<std::string, uint64_t>> ScanCounters::ToList() const {
  return {{"input_points", input_points},
          {"nonfinite_points", nonfinite_points},
          {"out_of_range_points", out_of_range_points},
          {"bad_ring_points", bad_ring_points},
          {"overwritten_points", overwritten_points},
          {"projected_points", projected_points},
          {"ground_points", ground_points},
          {"clustered_points", clustered_points},
          {"small_cluster_points", small_cluster_points},
          {"dynamic_tested", dynamic_tested},
          {"dynamic_in_free_space", dynamic_in_free_space},
          {"dynamic_clusters", dynamic_clusters},
          {"unconfirmed_clusters", unconfirmed_clusters},
          {"dynamic_points", dynamic_points},
          {"edge_features", edge_features},
          {"surf_features", surf_features},
          {"odom_correspondences", odom_correspondences},
          {"map_correspondences", map_correspondences},
          {"odom_iterations", static_cast<uint64_t>(odom_iterations)},
          {"map_iterations", static_cast<uint64_t>(map_iterations)},
          {"rings", static_cast<uint64_t>(rings)}};
}

std::vector<std::pair<std::string, double>> StageTimes::ToList() const {
  return {{"project", project_ms},   {"deskew", deskew_ms},   {"ground", ground_ms},
          {"segment", segment_ms},   {"dynamic", dynamic_ms}, {"features", features_ms},
          {"odometry", odometry_ms}, {"mapping", mapping_ms}, {"covariance", covariance_ms},
          {"total", total_ms}};
}

}  // namespace p3::lidar
