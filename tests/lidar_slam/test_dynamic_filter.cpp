// The moving-object test of dynamic.h on ray-cast range images with a known answer: a car
// driving along at the ego's speed, a parked car and an oncoming car, seen by a sensor moving
// at 10 m/s along x (one sweep every 0.1 s, every return fired at the sweep start).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <vector>

#include "p3/lidar/dynamic.h"
#include "p3/lidar/preprocess.h"
#include "sim_scene.h"

namespace {

using p3::lidar::DynamicFilter;
using p3::lidar::DynamicParams;
using p3::lidar::RangeImage;
using p3::lidar::ScanCounters;

constexpr int kRows = 32, kCols = 720;
constexpr double kStepM = 1.0, kDtS = 0.1, kGroundZ = -1.8;
constexpr double kMaxRangeM = 1e4;  // the road is hit far away by rays just below the horizon
constexpr int kLead = 3, kParked = 4, kOncoming = 5;  // cluster labels

// The world at sweep k (the sensor at x = k kStepM, z = 0): ground, then the boxes of the car
// driving along, the parked car and the oncoming car, in the order of their labels.
p3::lidar::test::Scene SceneAt(int k) {
  const double ego_x = k * kStepM, oncoming_x = 30.0 - (k - 11) * kStepM;  // 10 m/s towards
  p3::lidar::test::Scene scene;
  scene.ground_z = kGroundZ;
  scene.boxes = {{{ego_x + 8, -1, -1.5}, {ego_x + 12.5, 1, 0}},
                 {{28, 4, -1.5}, {32.5, 6, 0}},
                 {{oncoming_x, -5, -1.5}, {oncoming_x + 4.5, -3, 0}}};
  return scene;
}

// Label of a hit point: the box holding it (kLead + index), else the ground.
int LabelOf(const p3::lidar::test::Scene& scene, const Eigen::Vector3d& p) {
  constexpr double kEps = 1e-6;
  for (size_t i = 0; i < scene.boxes.size(); ++i) {
    const auto& b = scene.boxes[i];
    if ((p.array() >= b.lo.array() - kEps).all() && (p.array() <= b.hi.array() + kEps).all())
      return kLead + static_cast<int>(i);
  }
  return p3::lidar::kLabelGround;
}

// The range image of a scene seen from o with a label per cell (1 ground, box labels, 0 empty).
RangeImage Cast(const p3::lidar::test::Scene& scene, const Eigen::Vector3d& o,
                std::vector<int32_t>* labels) {
  RangeImage img;
  img.rows = kRows;
  img.cols = kCols;
  img.range.assign(kRows * kCols, -1.f);
  img.xyz.assign(kRows * kCols, Eigen::Vector3f::Zero());
  img.time_s.assign(kRows * kCols, 0.f);
  labels->assign(kRows * kCols, 0);
  for (int r = 0; r < kRows; ++r) {
    const double elev = (-20.0 + 25.0 * r / (kRows - 1)) * M_PI / 180.0;
    img.ring_elev_deg.push_back(elev * 180.0 / M_PI);
    for (int c = 0; c < kCols; ++c) {
      // Column c covers azimuth -pi + (c + 0.5) 2 pi / cols (dynamic.cpp's column lookup).
      const double az = -M_PI + (c + 0.5) * 2 * M_PI / kCols;
      const Eigen::Vector3d d(std::cos(elev) * std::cos(az), std::cos(elev) * std::sin(az),
                              std::sin(elev));
      double s = 0;
      if (!scene.Cast(o, d, kMaxRangeM, &s)) continue;
      img.range[img.idx(r, c)] = static_cast<float>(s);
      img.xyz[img.idx(r, c)] = (s * d).cast<float>();
      (*labels)[img.idx(r, c)] = LabelOf(scene, o + s * d);
    }
  }
  return img;
}

// The range image of sweep k with a label per cell.
RangeImage Sweep(int k, std::vector<int32_t>* labels) {
  return Cast(SceneAt(k), Eigen::Vector3d(k * kStepM, 0, 0), labels);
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
  DynamicParams params;
  params.require_static_evidence = false;  // the free-space test alone
  const Outcome o = DetectAtSweep11(params);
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

// The first step's hypothesis test (CountInFreeSpace): the ego moves 1 m between two sweeps
// past a building (taller than any vehicle: static class) with a car driving along at its
// speed. The true motion puts no building return into space the other sweep saw free; standing
// (the motion the car suggests) and twice the motion put the building's faces there.
TEST(DynamicFilter, FirstStepHypothesisTestRejectsTheMotionOfTheTraffic) {
  auto scene = [](int k) {
    p3::lidar::test::Scene s;
    s.ground_z = kGroundZ;
    s.boxes = {{{k * kStepM + 8, -1, -1.5}, {k * kStepM + 12.5, 1, 0}},  // car driving along
               {{6, 5, kGroundZ}, {26, 12, 6}}};                         // building
    return s;
  };
  std::vector<int32_t> l0, l1;
  const RangeImage first = Cast(scene(0), Eigen::Vector3d::Zero(), &l0);
  const RangeImage second = Cast(scene(1), Eigen::Vector3d(kStepM, 0, 0), &l1);
  const DynamicFilter filter{DynamicParams{}};
  auto count = [&](double step_m) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation().x() = step_m;
    return filter.CountInFreeSpace(first, l0, second, l1, T, kDtS);
  };
  const p3::lidar::FreeSpaceCount truth = count(kStepM), standing = count(0),
                                  double_step = count(2 * kStepM);
  std::printf(
      "static-class returns in free space: truth %llu, standing %llu, double %llu of %llu\n",
      static_cast<unsigned long long>(truth.free), static_cast<unsigned long long>(standing.free),
      static_cast<unsigned long long>(double_step.free),
      static_cast<unsigned long long>(truth.tested));
  EXPECT_GT(truth.tested, 500u);  // the building's returns only (the car is vehicle-sized)
  EXPECT_LE(truth.free, 2u);
  EXPECT_GT(standing.free, 50u);
  EXPECT_GT(double_step.free, 50u);
}

// Ground labelling (segmentation.cpp) with cars and a wall standing on the road: LeGO-LOAM's
// rule labels both ends of a flat link between rings, so the lowest return on each side (a
// flat link away from the road return before it) became ground, where no cluster test can see
// it move. ground_reject_feet leaves such feet to their objects. (Flat tops, a roof seen from
// above by a ground ring, are a flat surface either way: not counted here.)
std::pair<int, int> GroundCells(bool reject_feet, int* object_cells) {
  p3::lidar::test::Scene scene;
  scene.ground_z = kGroundZ;
  scene.boxes = {{{8, -1, kGroundZ}, {12.5, 1, kGroundZ + 1.5}},  // a car ahead
                 {{-6, 3, kGroundZ}, {-1.5, 5, kGroundZ + 1.5}},  // a car beside
                 {{-20, -9, kGroundZ}, {20, -8, kGroundZ + 6}}};  // a wall
  std::vector<int32_t> truth;
  const RangeImage img = Cast(scene, Eigen::Vector3d::Zero(), &truth);
  p3::lidar::LidarParams params;
  params.ground_reject_feet = reject_feet;
  ScanCounters counters;
  const std::vector<int32_t> labels = p3::lidar::SegmentGround(img, params, &counters);
  int on_objects = 0, on_road = 0;
  *object_cells = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const bool top = truth[i] >= kLead && std::abs(img.xyz[i].z() - (kGroundZ + 1.5)) < 1e-3;
    const bool object = truth[i] >= kLead && !top;
    *object_cells += object;
    on_objects += object && labels[i] == p3::lidar::kLabelGround;
    on_road += truth[i] == p3::lidar::kLabelGround && labels[i] == p3::lidar::kLabelGround;
  }
  return {on_objects, on_road};
}

TEST(GroundSegmentation, FeetOfCarsAndWallsAreNotGround) {
  int object_cells = 0;
  const auto [objects_before, road_before] = GroundCells(false, &object_cells);
  const auto [objects_after, road_after] = GroundCells(true, &object_cells);
  ASSERT_GT(object_cells, 500);
  std::printf("object side cells %d: ground before %d after %d; road ground %d -> %d\n",
              object_cells, objects_before, objects_after, road_before, road_after);
  EXPECT_GT(objects_before, 20);  // the defect, in this scene
  EXPECT_EQ(objects_after, 0);
  EXPECT_GT(road_after, 0.95 * road_before);
}

}  // namespace
