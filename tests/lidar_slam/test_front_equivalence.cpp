// The optimised front-end helpers against plain reference implementations: voxel downsampling
// (hash with rehashing vs std::map) and ring assignment by nearest beam elevation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "p3/lidar/preprocess.h"

namespace p3::lidar {
namespace {

// Per voxel: float centroid summed in input order, first return nearest to it; input order.
std::vector<uint32_t> ReferenceVoxel(const PointVec& pts, double leaf_m) {
  const float inv = static_cast<float>(1.0 / leaf_m);
  std::map<uint64_t, std::vector<uint32_t>> vox;
  for (uint32_t i = 0; i < pts.size(); ++i) vox[VoxelKey(pts[i], inv)].push_back(i);
  std::vector<uint32_t> out;
  for (const auto& [key, ids] : vox) {
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (uint32_t i : ids) c += pts[i];
    c /= static_cast<float>(ids.size());
    float best = std::numeric_limits<float>::max();
    uint32_t bi = 0;
    for (uint32_t i : ids) {
      const float d2 = (pts[i] - c).squaredNorm();
      if (d2 < best) best = d2, bi = i;
    }
    out.push_back(bi);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(FrontEquivalence, VoxelDownsampleMatchesReference) {
  std::mt19937 rng(7);
  for (size_t n : {size_t(0), size_t(1), size_t(300), size_t(40000)}) {
    for (double leaf : {0.05, 0.4, 3.0}) {
      std::uniform_real_distribution<float> u(-30.f, 30.f);
      PointVec pts(n);
      // Rings of points (runs in one voxel) and scattered points (many voxels: rehashing).
      for (size_t i = 0; i < n; ++i)
        pts[i] =
            i % 2 ? Eigen::Vector3f(u(rng), u(rng), u(rng) * 0.1f)
                  : Eigen::Vector3f(10.f * std::cos(i * 1e-3f), 10.f * std::sin(i * 1e-3f), -1.7f);
      const std::vector<uint32_t> got = VoxelDownsampleIndices(pts, leaf);
      EXPECT_EQ(got, ReferenceVoxel(pts, leaf)) << n << " points, leaf " << leaf;
      if (n > 1000 && leaf < 0.1) {
        EXPECT_GT(got.size(), n / 3);  // many voxels: the table grew
      }
    }
  }
}

TEST(FrontEquivalence, RingsByNearestElevation) {
  // HDL-32E model: 32 beams -30.67..+10.67 deg (rings.cpp), no ring field, shuffled order.
  LidarParams p;
  p.sensor = SensorModel::kHdl32;
  const double step = (10.67 + 30.67) / 31;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> off(-0.6, 0.6), az(-M_PI, M_PI);
  LidarScan scan;
  std::vector<int> expected;
  for (int i = 0; i < 20000; ++i) {
    const int k = i % 32;
    double o = off(rng);
    if (i % 97 == 0) o = (k == 0 ? -1 : 1) * 1.2 * step;  // next beam, or beyond the end beams
    const double el = (-30.67 + k * step + o) * M_PI / 180, a = az(rng), r = 5 + i % 40;
    PointXYZIRT q;
    q.x = static_cast<float>(r * std::cos(el) * std::cos(a));
    q.y = static_cast<float>(r * std::cos(el) * std::sin(a));
    q.z = static_cast<float>(r * std::sin(el));
    scan.points.push_back(q);
    const bool outside = (k == 0 && o < -step) || (k == 31 && o > step);
    int want = outside ? -1 : k + static_cast<int>(std::lround(o / step));
    expected.push_back(want);
  }
  const RingAssignment a = AssignRings(scan, p);
  ASSERT_EQ(a.rings, 32);
  int wrong = 0;
  for (size_t i = 0; i < expected.size(); ++i) wrong += a.ring[i] != expected[i];
  EXPECT_EQ(wrong, 0);
}

}  // namespace
}  // namespace p3::lidar
