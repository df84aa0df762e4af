// Ground and cluster segmentation on the range image (LeGO-LOAM groundRemoval, cloudSegmentation,
// labelComponents), and motion deskew.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "p3/lidar/covariance.h"
#include "p3/lidar/preprocess.h"

namespace p3::lidar {

std::vector<int32_t> SegmentGround(const RangeImage& img, const LidarParams& p, ScanCounters* c) {
  std::vector<int32_t> labels(img.range.size(), 0);
  int ground_rows = 0;
  for (int r = 0; r < img.rows; ++r)
    if (r < static_cast<int>(img.ring_elev_deg.size()) &&
        img.ring_elev_deg[r] < p.ground_max_elev_deg)
      ground_rows = r + 1;
  const float tan_slope = static_cast<float>(std::tan(p.ground_max_slope_deg * M_PI / 180.0));
  const float tan2 = tan_slope * tan_slope;
  // Links r -> r + 1 of a column: 1 flat, -1 steep, 0 a missing return; one past the ground
  // rows too (the top ground row's link upwards, for ground_reject_feet).
  const int num_links = std::min(ground_rows, img.rows - 1);
  std::vector<int8_t> link(std::max(num_links, 0));
  for (int col = 0; col < img.cols; ++col) {
    for (int r = 0; r < num_links; ++r) {
      const int lo = img.idx(r, col), up = img.idx(r + 1, col);
      if (img.range[lo] < 0 || img.range[up] < 0) {
        link[r] = 0;
        continue;
      }
      const Eigen::Vector3f d = img.xyz[up] - img.xyz[lo];
      // |atan2(dz, horizontal)| <= max slope, without the atan2.
      link[r] = d.z() * d.z() <= tan2 * (d.x() * d.x() + d.y() * d.y()) ? 1 : -1;
    }
    for (int r = 0; r + 1 < ground_rows; ++r) {
      if (link[r] != 1) continue;
      const bool lo_foot = p.ground_reject_feet && r > 0 && link[r - 1] == -1;
      const bool up_foot = p.ground_reject_feet && r + 1 < num_links && link[r + 1] == -1;
      if (!lo_foot) labels[img.idx(r, col)] = kLabelGround;
      if (!up_foot) labels[img.idx(r + 1, col)] = kLabelGround;
    }
  }
  for (int32_t l : labels) c->ground_points += (l == kLabelGround);
  return labels;
}

namespace {

// Mean vertical spacing between rows r and r+1 [rad].
std::vector<float> RowSpacing(const RangeImage& img) {
  std::vector<float> s(std::max(0, img.rows - 1), static_cast<float>(1.0 * M_PI / 180.0));
  for (int r = 0; r + 1 < img.rows && r + 1 < static_cast<int>(img.ring_elev_deg.size()); ++r)
    s[r] = static_cast<float>(
        std::max(0.05, std::fabs(img.ring_elev_deg[r + 1] - img.ring_elev_deg[r])) * M_PI / 180.0);
  return s;
}

}  // namespace

void SegmentClusters(const RangeImage& img, const LidarParams& p, std::vector<int32_t>* labels,
                     ScanCounters* c) {
  std::vector<int32_t>& L = *labels;
  const int R = img.rows, C = img.cols;
  const float alpha_h = static_cast<float>(2 * M_PI / C);
  const std::vector<float> alpha_v = RowSpacing(img);
  std::vector<float> sin_v(alpha_v.size()), cos_v(alpha_v.size());
  for (size_t k = 0; k < alpha_v.size(); ++k) {
    sin_v[k] = std::sin(alpha_v[k]);
    cos_v[k] = std::cos(alpha_v[k]);
  }
  const float sin_h = std::sin(alpha_h), cos_h = std::cos(alpha_h);
  const float tan_theta = std::tan(static_cast<float>(p.segment_theta_deg * M_PI / 180.0));
  thread_local std::vector<int> queue, members;    // kept between scans
  thread_local std::vector<int> queue_r, queue_c;  // row and column of queue[i]
  queue.resize(img.range.size());
  queue_r.resize(img.range.size());
  queue_c.resize(img.range.size());
  std::vector<uint8_t> row_hit(R);
  int next_id = 3;
  for (int start = 0; start < R * C; ++start) {
    if (L[start] != 0 || img.range[start] < 0) continue;
    const int id = next_id++;
    size_t head = 0, tail = 0;
    queue[tail] = start;
    queue_r[tail] = start / C;
    queue_c[tail++] = start % C;
    L[start] = id;
    members.clear();
    std::fill(row_hit.begin(), row_hit.end(), 0);
    while (head < tail) {
      const int k = queue[head], r = queue_r[head], col = queue_c[head];
      ++head;
      members.push_back(k);
      row_hit[r] = 1;
      const int nb_r[4] = {r - 1, r + 1, r, r};
      const int nb_c[4] = {col, col, (col + C - 1) % C, (col + 1) % C};
      for (int n = 0; n < 4; ++n) {
        if (nb_r[n] < 0 || nb_r[n] >= R) continue;
        const int q = img.idx(nb_r[n], nb_c[n]);
        if (L[q] != 0 || img.range[q] < 0) continue;
        const float d1 = std::max(img.range[k], img.range[q]);
        const float d2 = std::min(img.range[k], img.range[q]);
        const int vr = std::min(r, nb_r[n]);
        // LeGO-LOAM angle test: atan2(d2 sin a, d1 - d2 cos a) > theta.
        const float num = d2 * (n < 2 ? sin_v[vr] : sin_h);
        const float den = d1 - d2 * (n < 2 ? cos_v[vr] : cos_h);
        if (num > tan_theta * den || den <= 0) {
          L[q] = id;
          queue[tail] = q;
          queue_r[tail] = nb_r[n];
          queue_c[tail++] = nb_c[n];
        }
      }
    }
    int rows_spanned = 0;
    for (uint8_t h : row_hit) rows_spanned += h;
    const int n = static_cast<int>(members.size());
    const bool keep = n >= p.min_cluster_points ||
                      (n >= p.min_cluster_points_multi_ring && rows_spanned >= p.min_cluster_rings);
    if (keep) {
      c->clustered_points += n;
    } else {
      for (int k : members) L[k] = kLabelClutter;
      c->small_cluster_points += n;
    }
  }
}

namespace {

// Pose at fraction s = tau / dt of the interval, quantised in [0, 2] (kSteps + 1 values),
// each computed on first use.
class DeskewTable {
 public:
  static constexpr int kSteps = 1024;
  void Reset(const Eigen::Vector3d& w, const Eigen::Vector3d& v) {
    w_ = w;
    v_ = v;
    std::fill(std::begin(done_), std::end(done_), 0);
  }
  void Apply(const PointVec& in, const std::vector<float>& t, double dt_s, PointVec* out) {
    out->resize(in.size());
    for (size_t i = 0; i < in.size(); ++i) {
      const double s = std::clamp(t[i] / dt_s, 0.0, 2.0);
      const int k = static_cast<int>(std::lround(s / 2.0 * kSteps));
      if (!done_[k]) {
        const double sk = 2.0 * k / kSteps;
        R_[k] = ExpSO3(sk * w_).cast<float>();
        t_[k] = (sk * v_).cast<float>();
        done_[k] = 1;
      }
      (*out)[i] = R_[k] * in[i] + t_[k];
    }
  }

 private:
  Eigen::Vector3d w_, v_;
  Eigen::Matrix3f R_[kSteps + 1];
  Eigen::Vector3f t_[kSteps + 1];
  uint8_t done_[kSteps + 1] = {};
};

}  // namespace

FeatureSet DeskewFeatures(const FeatureSet& raw, const Eigen::Isometry3d& T_prev_cur, double dt_s) {
  if (!(dt_s > 0)) return raw;
  thread_local std::unique_ptr<DeskewTable> table;  // 54 kB, kept between calls
  if (!table) table = std::make_unique<DeskewTable>();
  table->Reset(LogSO3(T_prev_cur.linear()), T_prev_cur.translation());
  FeatureSet f;
  f.sharp_t = raw.sharp_t;
  f.less_sharp_t = raw.less_sharp_t;
  f.flat_t = raw.flat_t;
  f.less_flat_t = raw.less_flat_t;
  table->Apply(raw.sharp, raw.sharp_t, dt_s, &f.sharp);
  table->Apply(raw.less_sharp, raw.less_sharp_t, dt_s, &f.less_sharp);
  table->Apply(raw.flat, raw.flat_t, dt_s, &f.flat);
  table->Apply(raw.less_flat, raw.less_flat_t, dt_s, &f.less_flat);
  return f;
}

namespace {

// Open-addressing hash of voxel keys (linear probing, load <= 0.5), kept between calls.
struct VoxelHash {
  struct Slot {
    uint64_t key;
    int32_t voxel;  // -1 = empty
  };
  std::vector<Slot> slots;
  std::vector<uint64_t> keys;  // per voxel, for rehashing
  int shift = 64;

  void Reset(size_t n_pts) {
    size_t cap = 1024;
    while (cap < n_pts / 2) cap <<= 1;  // grows when more than cap / 2 voxels
    Resize(cap);
    keys.clear();
  }
  void Resize(size_t cap) {
    slots.assign(cap, Slot{0, -1});
    shift = 64 - __builtin_ctzll(cap);
  }
  // Fibonacci hashing: the top bits of the product mix all three 21-bit fields.
  size_t Home(uint64_t k) const { return (k * 0x9E3779B97F4A7C15ull) >> shift; }
  void Insert(uint64_t k, int32_t v) {
    const size_t mask = slots.size() - 1;
    size_t h = Home(k);
    while (slots[h].voxel >= 0) h = (h + 1) & mask;
    slots[h] = Slot{k, v};
  }
  // Voxel id of key k; a new id (= number of voxels so far) when k is new.
  int32_t Find(uint64_t k) {
    const size_t mask = slots.size() - 1;
    size_t h = Home(k);
    while (slots[h].voxel >= 0) {
      if (slots[h].key == k) return slots[h].voxel;
      h = (h + 1) & mask;
    }
    const int32_t v = static_cast<int32_t>(keys.size());
    slots[h] = Slot{k, v};
    keys.push_back(k);
    if (2 * keys.size() > slots.size()) {  // grow and rehash
      Resize(2 * slots.size());
      for (size_t i = 0; i < keys.size(); ++i) Insert(keys[i], static_cast<int32_t>(i));
    }
    return v;
  }
};

struct VoxelWork {
  VoxelHash hash;
  std::vector<int32_t> voxel_of;
  std::vector<Eigen::Vector3f> sum;
  std::vector<int> cnt;
  std::vector<float> best_d2;
  std::vector<uint32_t> best;
  std::vector<uint8_t> chosen;
};

}  // namespace

// Per occupied voxel (numbered in order of first occurrence) the centroid, summed in input
// order, then the first return nearest to it; output in input order.
std::vector<uint32_t> VoxelDownsampleIndices(const PointVec& pts, double leaf_m) {
  std::vector<uint32_t> out;
  if (leaf_m <= 0) {
    out.resize(pts.size());
    for (uint32_t i = 0; i < pts.size(); ++i) out[i] = i;
    return out;
  }
  thread_local VoxelWork w;
  const float inv = static_cast<float>(1.0 / leaf_m);
  const size_t n = pts.size();
  w.hash.Reset(n);
  w.voxel_of.resize(n);
  w.sum.clear();
  w.cnt.clear();
  uint64_t last_key = 0;
  int32_t last_v = -1;
  for (size_t i = 0; i < n; ++i) {
    // Consecutive returns of a ring mostly share a voxel: skip the hash then.
    const uint64_t key = VoxelKey(pts[i], inv);
    const int32_t v = (last_v >= 0 && key == last_key) ? last_v : w.hash.Find(key);
    last_key = key;
    last_v = v;
    if (v == static_cast<int32_t>(w.sum.size())) {
      w.sum.push_back(Eigen::Vector3f::Zero());
      w.cnt.push_back(0);
    }
    w.voxel_of[i] = v;
    w.sum[v] += pts[i];
    w.cnt[v]++;
  }
  const size_t nv = w.sum.size();
  w.best_d2.assign(nv, std::numeric_limits<float>::max());
  w.best.assign(nv, 0);
  for (size_t v = 0; v < nv; ++v) w.sum[v] /= static_cast<float>(w.cnt[v]);
  for (size_t i = 0; i < n; ++i) {
    const int v = w.voxel_of[i];
    const float d2 = (pts[i] - w.sum[v]).squaredNorm();
    if (d2 < w.best_d2[v]) {
      w.best_d2[v] = d2;
      w.best[v] = static_cast<uint32_t>(i);
    }
  }
  w.chosen.assign(n, 0);  // input order without a sort
  for (size_t v = 0; v < nv; ++v) w.chosen[w.best[v]] = 1;
  out.reserve(nv);
  for (size_t i = 0; i < n; ++i)
    if (w.chosen[i]) out.push_back(static_cast<uint32_t>(i));
  return out;
}

PointVec TransformedPoints(const PointVec& pts, const Eigen::Isometry3d& T) {
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  PointVec out(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) out[i] = R * pts[i] + t;
  return out;
}

PointVec VoxelDownsample(const PointVec& pts, double leaf_m) {
  if (leaf_m <= 0) return pts;
  PointVec out;
  for (uint32_t i : VoxelDownsampleIndices(pts, leaf_m)) out.push_back(pts[i]);
  return out;
}

}  // namespace p3::lidar
