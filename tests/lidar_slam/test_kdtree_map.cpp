// Equivalence of KdTree3f and VoxelMap with the implementations they replaced: nanoflann 1.4.2
// (leaf size 10, the former KdTree3f) and the former std::unordered_map VoxelMap, kept here as
// references. Same neighbours (indices, order, float distances, ties included) and the same
// representative points in the same order.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <nanoflann.hpp>
#include <random>
#include <unordered_map>

#include "p3/lidar/kdtree.h"
#include "p3/lidar/local_map.h"
#include "p3/lidar/preprocess.h"

namespace {

using p3::lidar::KdTree3f;
using p3::lidar::VoxelMap;
using Cloud = std::vector<Eigen::Vector3f>;

// ---- reference KD-tree: nanoflann with the former bounded result set ----
class RefKnn {
 public:
  using DistanceType = float;
  using IndexType = uint32_t;
  using CountType = size_t;
  RefKnn(size_t k, uint32_t* idx, float* d2, float bound2)
      : idx_(idx), d2_(d2), k_(k), bound2_(bound2) {}
  size_t size() const { return n_; }
  bool full() const { return n_ == k_; }
  float worstDist() const { return n_ == k_ ? d2_[k_ - 1] : bound2_; }
  bool addPoint(float d, uint32_t i) {
    if (!(d < worstDist())) return true;
    size_t j = n_ < k_ ? n_++ : k_ - 1;
    for (; j > 0 && d2_[j - 1] > d; --j) {
      d2_[j] = d2_[j - 1];
      idx_[j] = idx_[j - 1];
    }
    d2_[j] = d;
    idx_[j] = i;
    return true;
  }

 private:
  uint32_t* idx_;
  float* d2_;
  size_t k_, n_ = 0;
  float bound2_;
};

struct RefTree {
  struct Adaptor {
    Cloud pts;
    size_t kdtree_get_point_count() const { return pts.size(); }
    float kdtree_get_pt(size_t i, size_t d) const { return pts[i][d]; }
    template <class B>
    bool kdtree_get_bbox(B&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>,
                                                   Adaptor, 3, uint32_t>;
  Adaptor data;
  std::unique_ptr<Tree> tree;
  float bound2 = std::numeric_limits<float>::max();
  explicit RefTree(const Cloud& pts, double r_m) {
    data.pts = pts;
    if (r_m > 0) bound2 = static_cast<float>(r_m * r_m * (1 + 1e-5));
    tree = std::make_unique<Tree>(3, data, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
  int Knn(const Eigen::Vector3f& q, int k, uint32_t* idx, float* d2) const {
    if (data.pts.empty()) return 0;
    RefKnn r(k, idx, d2, bound2);
    tree->findNeighbors(r, q.data(), nanoflann::SearchParams());
    return static_cast<int>(r.size());
  }
};

// ---- reference voxel map: the former implementation ----
class RefVoxelMap {
 public:
  explicit RefVoxelMap(double leaf_m) : inv_leaf_(static_cast<float>(1.0 / leaf_m)) {}
  void Add(uint32_t id, const Cloud& pts) {
    for (const Eigen::Vector3f& p : pts) {
      Voxel& v = Touch(p);
      v.pts.push_back(p);
      v.ids.push_back(id);
    }
  }
  void DropBefore(uint32_t first_live, const Cloud& pts) {
    first_live_ = std::max(first_live_, first_live);
    for (const Eigen::Vector3f& p : pts) Touch(p);
  }
  const Cloud& Points() {
    for (uint64_t key : dirty_) {
      auto it = voxels_.find(key);
      if (it != voxels_.end() && it->second.dirty) Refresh(key, &it->second);
    }
    dirty_.clear();
    return out_;
  }

 private:
  struct Voxel {
    Cloud pts;
    std::vector<uint32_t> ids;
    int32_t out = -1;
    bool dirty = false;
  };
  Voxel& Touch(const Eigen::Vector3f& p) {
    const uint64_t key = p3::lidar::VoxelKey(p, inv_leaf_);
    Voxel& v = voxels_[key];
    if (!v.dirty) {
      v.dirty = true;
      dirty_.push_back(key);
    }
    return v;
  }
  void Refresh(uint64_t key, Voxel* v) {
    v->dirty = false;
    size_t dead = 0;
    while (dead < v->ids.size() && v->ids[dead] < first_live_) ++dead;
    v->pts.erase(v->pts.begin(), v->pts.begin() + dead);
    v->ids.erase(v->ids.begin(), v->ids.begin() + dead);
    if (v->pts.empty()) {
      if (v->out >= 0) {
        const int32_t i = v->out;
        out_[i] = out_.back();
        out_key_[i] = out_key_.back();
        out_.pop_back();
        out_key_.pop_back();
        if (i < static_cast<int32_t>(out_.size())) voxels_[out_key_[i]].out = i;
      }
      voxels_.erase(key);
      return;
    }
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (const Eigen::Vector3f& p : v->pts) c += p;
    c /= static_cast<float>(v->pts.size());
    float best = std::numeric_limits<float>::max();
    size_t bi = 0;
    for (size_t i = 0; i < v->pts.size(); ++i) {
      const float d2 = (v->pts[i] - c).squaredNorm();
      if (d2 < best) best = d2, bi = i;
    }
    if (v->out < 0) {
      v->out = static_cast<int32_t>(out_.size());
      out_.push_back(v->pts[bi]);
      out_key_.push_back(key);
    } else {
      out_[v->out] = v->pts[bi];
    }
  }
  float inv_leaf_;
  uint32_t first_live_ = 0;
  std::unordered_map<uint64_t, Voxel> voxels_;
  std::vector<uint64_t> dirty_;
  Cloud out_;
  std::vector<uint64_t> out_key_;
};

// ---- clouds ----
Cloud Uniform(std::mt19937& g, size_t n, float half) {
  std::uniform_real_distribution<float> u(-half, half);
  Cloud c(n);
  for (auto& p : c) p = Eigen::Vector3f(u(g), u(g), u(g));
  return c;
}

// Walls and a ground plane seen along a drive: many returns per voxel, like the feature maps.
Cloud Scene(std::mt19937& g, size_t n, float x0) {
  std::uniform_real_distribution<float> u(0, 1);
  std::normal_distribution<float> noise(0, 0.02f);
  Cloud c(n);
  for (auto& p : c) {
    const float s = u(g), t = u(g), x = x0 + 40 * s - 20;
    switch (static_cast<int>(u(g) * 3)) {
      case 0:
        p = Eigen::Vector3f(x, 8 + noise(g), 6 * t);
        break;
      case 1:
        p = Eigen::Vector3f(x, -7 + noise(g), 10 * t);
        break;
      default:
        p = Eigen::Vector3f(x, 30 * t - 15, -1.7f + noise(g));
    }
  }
  return c;
}

// Integer grid: equal coordinates and exactly tied distances everywhere.
Cloud Grid(int n, float step) {
  Cloud c;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n / 2; ++k) c.emplace_back(i * step, j * step, k * step);
  return c;
}

void ExpectSameKnn(const Cloud& pts, const Cloud& queries, double r_m) {
  KdTree3f tree;
  tree.SetSearchRadius(r_m);
  tree.Build(Uniform(*std::make_unique<std::mt19937>(9), 50, 3));  // reuse of buffers
  tree.Build(pts);
  const RefTree ref(pts, r_m);
  ASSERT_EQ(tree.size(), pts.size());
  for (size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(tree.point(i), pts[i]);
  for (int k : {1, 2, 5, 10, 25}) {
    std::vector<uint32_t> ia(k), ib(k);
    std::vector<float> da(k), db(k);
    for (const Eigen::Vector3f& q : queries) {
      const int na = tree.Knn(q, k, ia.data(), da.data());
      const int nb = ref.Knn(q, k, ib.data(), db.data());
      ASSERT_EQ(na, nb) << "k " << k;
      for (int j = 0; j < na; ++j) {
        ASSERT_EQ(ia[j], ib[j]) << "k " << k << " rank " << j;
        ASSERT_EQ(da[j], db[j]) << "k " << k << " rank " << j;
      }
    }
  }
}

TEST(KdTree3f, SameAsNanoflannOnRandomClouds) {
  std::mt19937 g(1);
  for (size_t n : {0, 1, 2, 7, 10, 11, 21, 100, 5000}) {
    const Cloud pts = Uniform(g, n, 10);
    Cloud q = Uniform(g, 300, 12);
    q.insert(q.end(), pts.begin(), pts.begin() + std::min<size_t>(n, 100));
    ExpectSameKnn(pts, q, 0);
    ExpectSameKnn(pts, q, 1.0);
  }
}

TEST(KdTree3f, SameAsNanoflannOnScenesAndTies) {
  std::mt19937 g(2);
  const Cloud scene = Scene(g, 30000, 0);
  ExpectSameKnn(scene, Scene(g, 3000, 1), 1.0);
  ExpectSameKnn(scene, Scene(g, 1000, 1), 0);
  const Cloud grid = Grid(16, 0.5f);
  Cloud q = grid;
  for (auto& p : q) p += Eigen::Vector3f(0.25f, 0, 0);  // equidistant from two grid points
  q.insert(q.end(), grid.begin(), grid.end());
  ExpectSameKnn(grid, q, 0);
  ExpectSameKnn(grid, q, 0.6);
  Cloud dup = Uniform(g, 200, 2);
  dup.insert(dup.end(), dup.begin(), dup.end());  // every point twice
  ExpectSameKnn(dup, dup, 0);
  ExpectSameKnn(Cloud(50, Eigen::Vector3f(1, 2, 3)), Uniform(g, 20, 3), 0);  // all equal
}

TEST(KdTree3f, KnnIsTheBruteForceAnswer) {
  std::mt19937 g(3);
  const Cloud pts = Uniform(g, 2000, 5);
  KdTree3f tree;
  tree.Build(pts);
  uint32_t idx[8];
  float d2[8];
  for (const Eigen::Vector3f& q : Uniform(g, 200, 6)) {
    std::vector<std::pair<float, uint32_t>> all;
    for (uint32_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector3f d = q - pts[i];
      all.push_back({d.x() * d.x() + d.y() * d.y() + d.z() * d.z(), i});
    }
    std::sort(all.begin(), all.end());
    ASSERT_EQ(tree.Knn(q, 8, idx, d2), 8);
    for (int j = 0; j < 8; ++j) {
      EXPECT_EQ(d2[j], all[j].first);
      EXPECT_EQ(idx[j], all[j].second);
    }
  }
}

// A sliding window of keyframes, as LidarOdometry uses the map: same points, same order.
void ExpectSameVoxelMap(double leaf_m, int window, int frames, bool real_scene) {
  std::mt19937 g(4);
  VoxelMap a(leaf_m);
  RefVoxelMap b(leaf_m);
  std::vector<Cloud> kf;
  for (int f = 0; f < frames; ++f) {
    kf.push_back(real_scene ? Scene(g, 4000 + 50 * (f % 7), 0.7f * f)
                            : Uniform(g, 300 + 37 * (f % 5), 2));
    a.Add(f, kf.back());
    b.Add(f, kf.back());
    if (f >= window) {
      a.DropBefore(f - window + 1, kf[f - window]);
      b.DropBefore(f - window + 1, kf[f - window]);
    }
    if (f % 3 == 2) continue;  // several keyframes between two refreshes too
    const Cloud& pa = a.Points();
    const Cloud& pb = b.Points();
    ASSERT_EQ(pa.size(), pb.size()) << "frame " << f;
    for (size_t i = 0; i < pa.size(); ++i) ASSERT_EQ(pa[i], pb[i]) << "frame " << f << " " << i;
  }
  a.Clear();
  a.Add(0, kf[0]);
  RefVoxelMap c(leaf_m);
  c.Add(0, kf[0]);
  EXPECT_EQ(a.Points(), c.Points());
}

TEST(VoxelMap, SameAsFormerMapOnSlidingWindows) {
  ExpectSameVoxelMap(0.4, 5, 40, true);
  ExpectSameVoxelMap(0.8, 12, 60, true);
  ExpectSameVoxelMap(0.3, 3, 30, false);   // dense: many returns per voxel
  ExpectSameVoxelMap(0.05, 4, 30, false);  // sparse: one return per voxel, many erasures
}

// Dense voxels (many chunks each, drops ending mid-chunk), several keyframes dropped at once
// (concatenated returns) and drops given other returns than Add got (the hashing fallback).
TEST(VoxelMap, SameAsFormerMapOnDenseVoxelsAndBatchedDrops) {
  std::mt19937 g(6);
  VoxelMap a(0.4);
  RefVoxelMap b(0.4);
  std::vector<Cloud> kf;
  uint32_t first_live = 0;
  for (int f = 0; f < 60; ++f) {
    kf.push_back(Uniform(g, f % 9 == 4 ? 3 : 200 + 97 * (f % 4), 0.6f + 0.1f * (f % 3)));
    a.Add(f, kf.back());
    b.Add(f, kf.back());
    const uint32_t drop = std::min<uint32_t>(f % 5 == 0 ? 2 : (f > 6 ? 1 : 0), f - first_live);
    Cloud pts;
    for (uint32_t k = first_live; k < first_live + drop; ++k)
      pts.insert(pts.end(), kf[k].begin(), kf[k].end());
    if (f % 7 == 3) pts.resize(pts.size() / 2);  // not the dropped returns
    first_live += drop;
    a.DropBefore(first_live, pts);
    b.DropBefore(first_live, pts);
    if (f % 4 == 1) continue;
    const Cloud& pa = a.Points();
    const Cloud& pb = b.Points();
    ASSERT_EQ(pa.size(), pb.size()) << "frame " << f;
    for (size_t i = 0; i < pa.size(); ++i) ASSERT_EQ(pa[i], pb[i]) << "frame " << f << " " << i;
  }
}

TEST(VoxelMap, EqualsVoxelDownsampleOfLiveKeyframes) {
  std::mt19937 g(5);
  VoxelMap m(0.5);
  std::vector<Cloud> kf;
  for (int f = 0; f < 8; ++f) {
    kf.push_back(Scene(g, 3000, 1.0f * f));
    m.Add(f, kf.back());
    if (f >= 4) m.DropBefore(f - 3, kf[f - 4]);
  }
  Cloud all;
  for (int f = 4; f < 8; ++f) all.insert(all.end(), kf[f].begin(), kf[f].end());
  Cloud want = p3::lidar::VoxelDownsample(all, 0.5), got = m.Points();
  auto less = [](const Eigen::Vector3f& x, const Eigen::Vector3f& y) {
    return std::lexicographical_compare(x.data(), x.data() + 3, y.data(), y.data() + 3);
  };
  std::sort(want.begin(), want.end(), less);
  std::sort(got.begin(), got.end(), less);
  EXPECT_EQ(got, want);
}

}  // namespace
