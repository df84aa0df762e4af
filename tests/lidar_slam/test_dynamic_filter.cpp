// The moving-object test of dynamic.h on ray-cast range images with a known answer: a car
// driving along at the ego's speed, a parked car and an oncoming car, seen by a sensor moving
// at 10 m/s along x (one sweep every 0.1 s, every return fired at the sweep start).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

#include "p3/lidar/dynamic.h"

namespace {

using p3::lidar::DynamicFilter;
using p3::lidar::DynamicParams;
using p3::lidar::RangeImage;
using p3::lidar::ScanCounters;

constexpr int kRows = 32, kCols = 720;
constexpr double kStepM = 1.0, kDtS = 0.1, kGroundZ = -1.8;
constexpr int kLead = 3, kParked = 4, kOncoming = 5;  // cluster labels

struct Box {
  Eigen::Vector3d lo, hi;
  int label;
};

// Boxes in the world at sweep k (the sensor at x = k kStepM, z = 0).
std::vector<Box> Scene(int k) {
  const double ego_x = k * kStepM, oncoming_x = 30.0 - (k - 11) * kStepM;  // 10 m/s towards
  return {{{ego_x + 8, -1, -1.5}, {ego_x + 12.5, 1, 0}, kLead},
          {{28, 4, -1.5}, {32.5, 6, 0}, kParked},
          {{oncoming_x, -5, -1.5}, {oncoming_x + 4.5, -3, 0}, kOncoming}};
}

// Slab intersection: the entry distance along unit dir d from o, or +inf.
double Hit(const Box& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return t1;
      continue;
    }
    double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 ? t0 : std::numeric_limits<double>::infinity();
}

// The range image of sweep k with a label per cell (1 ground, box labels, 0 empty).
RangeImage Sweep(int k, std::vector<int32_t>* labels) {
  RangeImage img;
  img.rows = kRows;
  img.cols = kCols;
  img.range.assign(kRows * kCols, -1.f);
  img.xyz.assign(kRows * kCols, Eigen::Vector3f::Zero());
  img.time_s.assign(kRows * kCols, 0.f);
  labels->assign(kRows * kCols, 0);
  const Eigen::Vector3d o(k * kStepM, 0, 0);
  const std::vector<Box> boxes = Scene(k);
  for (int r = 0; r < kRows; ++r) {
    const double elev = (-20.0 + 25.0 * r / (kRows - 1)) * M_PI / 180.0;
    img.ring_elev_deg.push_back(elev * 180.0 / M_PI);
    for (int c = 0; c < kCols; ++c) {
      // Column c covers azimuth -pi + (c + 0.5) 2 pi / cols (dynamic.cpp's column lookup).
      const double az = -M_PI + (c + 0.5) * 2 * M_PI / kCols;
      const Eigen::Vector3d d(std::cos(elev) * std::cos(az), std::cos(elev) * std::sin(az),
                              std::sin(elev));
      double best = d.z() < 0 ? kGroundZ / d.z() : std::numeric_limits<double>::infinity();
      int label = std::isfinite(best) ? p3::lidar::kLabelGround : 0;
      for (const Box& b : boxes) {
        const double t = Hit(b, o, d);
        if (t < best) best = t, label = b.label;
      }
      if (!std::isfinite(best)) continue;
      img.range[img.idx(r, c)] = static_cast<float>(best);
      img.xyz[img.idx(r, c)] = (best * d).cast<float>();
      (*labels)[img.idx(r, c)] = label;
    }
  }
  return img;
}

Eigen::Isometry3d At(int k) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(k * kStepM, 0, 0);
  return T;
}

struct Outcome {
  int lead_set_aside = 0, lead_cells = 0, parked_set_aside = 0, parked_cells = 0;
  int oncoming_set_aside = 0, oncoming_cells = 0;
  ScanCounters counters;
};

Outcome DetectAtSweep11(const DynamicParams& params) {
  DynamicFilter filter(params);
  std::vector<int32_t> labels;
  for (int k = 0; k <= 10; ++k) filter.AddReference(Sweep(k, &labels), At(k), At(1), kDtS);
  const RangeImage img = Sweep(11, &labels);
  const std::vector<int32_t> truth = labels;
  std::vector<uint8_t> dynamic;
  Outcome o;
  filter.Detect(img, At(11), At(1), kDtS, 0.02, &labels, &dynamic, &o.counters);
  for (size_t i = 0; i < truth.size(); ++i) {
    const int aside = dynamic[i] && labels[i] == p3::lidar::kLabelClutter;
    if (truth[i] == kLead) o.lead_cells++, o.lead_set_aside += aside;
    if (truth[i] == kParked) o.parked_cells++, o.parked_set_aside += aside;
    if (truth[i] == kOncoming) o.oncoming_cells++, o.oncoming_set_aside += aside;
  }
  return o;
}

TEST(DynamicFilter, FreeSpaceFindsTheOncomingCarButNotTheOneDrivingAlong) {
  const Outcome o = DetectAtSweep11(DynamicParams{});
  ASSERT_GT(o.lead_cells, 20);
  ASSERT_GT(o.parked_cells, 20);
  ASSERT_GT(o.oncoming_cells, 20);
  EXPECT_EQ(o.oncoming_set_aside, o.oncoming_cells);
  EXPECT_EQ(o.counters.dynamic_clusters, 1u);
  // The earlier sweeps saw the car driving along in that very direction, nearer: never free.
  EXPECT_EQ(o.lead_set_aside, 0);
  EXPECT_EQ(o.parked_set_aside, 0);
  EXPECT_EQ(o.counters.unconfirmed_clusters, 0u);
}

TEST(DynamicFilter, StaticEvidenceSetsAsideTheCarDrivingAlongAndKeepsTheParkedOne) {
  DynamicParams params;
  params.require_static_evidence = true;
  const Outcome o = DetectAtSweep11(params);
  EXPECT_EQ(o.lead_set_aside, o.lead_cells);
  EXPECT_EQ(o.parked_set_aside, 0);  // seen where it is by the sweep 10 scans back
  EXPECT_EQ(o.oncoming_set_aside, o.oncoming_cells);
  EXPECT_EQ(o.counters.dynamic_clusters, 1u);
  EXPECT_EQ(o.counters.unconfirmed_clusters, 1u);
}

}  // namespace
