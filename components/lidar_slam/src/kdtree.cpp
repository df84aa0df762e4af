// KD-tree over 3D points. Build and search follow nanoflann 1.4.2's KDTreeSingleIndexAdaptor
// (middle split of the node box, the same float arithmetic and visiting order), so Knn gives
// the answers nanoflann gives, ties included; here the points are stored in leaf order, the
// nodes in one flat array and every buffer is reused across Build() calls.
#include "p3/lidar/kdtree.h"

#include <array>
#include <limits>
#include <numeric>

namespace p3::lidar {
namespace {

constexpr size_t kLeafSize = 10;  // nanoflann's leaf_max_size (points per leaf, at most)

// KNN result whose worst distance starts at a bound instead of infinity: the search prunes
// every branch beyond it. Sorted insertion; an equal distance goes after the earlier ones.
class BoundedKnn {
 public:
  BoundedKnn(size_t k, uint32_t* idx, float* d2, float bound2)
      : idx_(idx), d2_(d2), k_(k), bound2_(bound2) {}
  size_t size() const { return n_; }
  float worstDist() const { return n_ == k_ ? d2_[k_ - 1] : bound2_; }
  void addPoint(float d, uint32_t i) {
    if (!(d < worstDist())) return;
    size_t j = n_ < k_ ? n_++ : k_ - 1;
    for (; j > 0 && d2_[j - 1] > d; --j) {
      d2_[j] = d2_[j - 1];
      idx_[j] = idx_[j - 1];
    }
    d2_[j] = d;
    idx_[j] = i;
  }

 private:
  uint32_t* idx_;
  float* d2_;
  size_t k_, n_ = 0;
  float bound2_;
};

struct Interval {
  float low, high;
};
using Box = std::array<Interval, 3>;

}  // namespace

struct KdTree3f::Impl {
  struct Node {
    int32_t feat;   // split dimension, -1 = leaf
    uint32_t a, b;  // leaf: point range [a, b); inner: child nodes
    float lo, hi;   // inner: max of the low child, min of the high child along feat
  };
  std::vector<Eigen::Vector3f> input;  // input order, for point()
  std::vector<Eigen::Vector3f> pts;    // leaf order
  std::vector<uint32_t> index;         // input index of each pts entry
  std::vector<Node> nodes;             // nodes[0] = root
  Box root_box{};
  float bound2 = std::numeric_limits<float>::max();

  uint32_t Divide(size_t left, size_t right, Box& box);
  void MiddleSplit(size_t ind, size_t count, size_t* index_out, int* cutfeat, float* cutval,
                   const Box& box);
  void PlaneSplit(size_t ind, size_t count, int feat, float cutval, size_t* lim1, size_t* lim2);
  void Swap(size_t i, size_t j) {
    std::swap(pts[i], pts[j]);
    std::swap(index[i], index[j]);
  }
  void MinMax(size_t ind, size_t count, int d, float* mn, float* mx) const {
    float lo = pts[ind][d], hi = lo;
    for (size_t i = 1; i < count; ++i) {
      const float v = pts[ind + i][d];
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
    *mn = lo, *mx = hi;
  }
  void Search(BoundedKnn& r, const float* q, uint32_t node, float mindist2, float* dists) const;
};

// nanoflann divideTree: leaves hold <= kLeafSize points; box enters as the parent's box cut at
// the split value and leaves as the exact box of the node's points.
uint32_t KdTree3f::Impl::Divide(size_t left, size_t right, Box& box) {
  const uint32_t id = static_cast<uint32_t>(nodes.size());
  nodes.emplace_back();
  if (right - left <= kLeafSize) {
    nodes[id] = {-1, static_cast<uint32_t>(left), static_cast<uint32_t>(right), 0.f, 0.f};
    for (int d = 0; d < 3; ++d) box[d].low = box[d].high = pts[left][d];
    for (size_t k = left + 1; k < right; ++k)
      for (int d = 0; d < 3; ++d) {
        if (box[d].low > pts[k][d]) box[d].low = pts[k][d];
        if (box[d].high < pts[k][d]) box[d].high = pts[k][d];
      }
    return id;
  }
  size_t idx;
  int feat;
  float cutval;
  MiddleSplit(left, right - left, &idx, &feat, &cutval, box);
  Box lbox = box, rbox = box;
  lbox[feat].high = cutval;
  const uint32_t c1 = Divide(left, left + idx, lbox);
  rbox[feat].low = cutval;
  const uint32_t c2 = Divide(left + idx, right, rbox);
  nodes[id] = {feat, c1, c2, lbox[feat].high, rbox[feat].low};
  for (int d = 0; d < 3; ++d) {
    box[d].low = std::min(lbox[d].low, rbox[d].low);
    box[d].high = std::max(lbox[d].high, rbox[d].high);
  }
  return id;
}

// nanoflann middleSplit_: widest box side (largest point spread among near-widest sides), cut at
// the box middle clamped to the points, split index kept near the middle.
void KdTree3f::Impl::MiddleSplit(size_t ind, size_t count, size_t* index_out, int* cutfeat,
                                 float* cutval, const Box& box) {
  const float kEps = 0.00001f;
  float max_span = box[0].high - box[0].low;
  for (int d = 1; d < 3; ++d) max_span = std::max(max_span, box[d].high - box[d].low);
  float max_spread = -1, cut_min = 0, cut_max = 0;
  *cutfeat = 0;
  bool have = false;
  for (int d = 0; d < 3; ++d) {
    const float span = box[d].high - box[d].low;
    if (!(span > (1 - kEps) * max_span)) continue;
    float mn, mx;
    MinMax(ind, count, d, &mn, &mx);
    if (mx - mn > max_spread) {
      *cutfeat = d, max_spread = mx - mn, cut_min = mn, cut_max = mx;
      have = true;
    }
  }
  if (!have) MinMax(ind, count, 0, &cut_min, &cut_max);
  const float split = (box[*cutfeat].low + box[*cutfeat].high) / 2;
  *cutval = split < cut_min ? cut_min : (split > cut_max ? cut_max : split);
  size_t lim1, lim2;
  PlaneSplit(ind, count, *cutfeat, *cutval, &lim1, &lim2);
  if (lim1 > count / 2)
    *index_out = lim1;
  else if (lim2 < count / 2)
    *index_out = lim2;
  else
    *index_out = count / 2;
}

// nanoflann planeSplit: [0, lim1) < cutval, [lim1, lim2) == cutval, [lim2, count) > cutval,
// with the same swaps.
void KdTree3f::Impl::PlaneSplit(size_t ind, size_t count, int d, float cutval, size_t* lim1,
                                size_t* lim2) {
  size_t left = 0, right = count - 1;
  bool not_above = false;  // a return ending in [lim1, count) is not > cutval (== or NaN)
  for (;;) {
    while (left <= right && pts[ind + left][d] < cutval) ++left;
    if (left <= right) not_above |= !(pts[ind + left][d] > cutval);
    while (right && left <= right && pts[ind + right][d] >= cutval) {
      not_above |= !(pts[ind + right][d] > cutval);
      --right;
    }
    if (left > right || !right) break;
    Swap(ind + left, ind + right);
    ++left;
    --right;
  }
  *lim1 = left;
  // Without such a return the second pass below would move nothing and end at lim1.
  if (!not_above) {
    *lim2 = left;
    return;
  }
  right = count - 1;
  for (;;) {
    while (left <= right && pts[ind + left][d] <= cutval) ++left;
    while (right && left <= right && pts[ind + right][d] > cutval) --right;
    if (left > right || !right) break;
    Swap(ind + left, ind + right);
    ++left;
    --right;
  }
  *lim2 = left;
}

// nanoflann searchLevel (eps = 0): nearer child first, the other one unless its box distance
// (per-dimension cut distances, updated incrementally) exceeds the current worst distance.
void KdTree3f::Impl::Search(BoundedKnn& r, const float* q, uint32_t id, float mindist2,
                            float* dists) const {
  const Node& n = nodes[id];
  if (n.feat < 0) {
    const float worst = r.worstDist();
    for (uint32_t i = n.a; i < n.b; ++i) {
      const float* p = pts[i].data();
      float d2 = 0;
      for (int d = 0; d < 3; ++d) {
        const float diff = q[d] - p[d];
        d2 += diff * diff;
      }
      if (d2 < worst) r.addPoint(d2, i);
    }
    return;
  }
  const int d = n.feat;
  const float val = q[d];
  const float diff1 = val - n.lo, diff2 = val - n.hi;
  uint32_t best = n.a, other = n.b;
  float cut = (val - n.hi) * (val - n.hi);
  if (!(diff1 + diff2 < 0)) best = n.b, other = n.a, cut = (val - n.lo) * (val - n.lo);
  Search(r, q, best, mindist2, dists);
  const float dst = dists[d];
  mindist2 = mindist2 + cut - dst;
  dists[d] = cut;
  if (mindist2 <= r.worstDist()) Search(r, q, other, mindist2, dists);
  dists[d] = dst;
}

KdTree3f::KdTree3f() : impl_(std::make_unique<Impl>()) {}
KdTree3f::~KdTree3f() = default;
KdTree3f::KdTree3f(KdTree3f&&) noexcept = default;
KdTree3f& KdTree3f::operator=(KdTree3f&&) noexcept = default;

void KdTree3f::Build(const std::vector<Eigen::Vector3f>& pts) {
  Impl& m = *impl_;
  m.input.assign(pts.begin(), pts.end());
  m.pts.assign(pts.begin(), pts.end());
  m.index.resize(pts.size());
  std::iota(m.index.begin(), m.index.end(), 0u);
  m.nodes.clear();
  if (pts.empty()) return;
  m.nodes.reserve(2 * (pts.size() / (kLeafSize / 2) + 1));
  for (int d = 0; d < 3; ++d) m.root_box[d].low = m.root_box[d].high = pts[0][d];
  for (const Eigen::Vector3f& p : pts)
    for (int d = 0; d < 3; ++d) {
      if (p[d] < m.root_box[d].low) m.root_box[d].low = p[d];
      if (p[d] > m.root_box[d].high) m.root_box[d].high = p[d];
    }
  Box box = m.root_box;
  m.Divide(0, pts.size(), box);
}

size_t KdTree3f::size() const { return impl_->input.size(); }

const Eigen::Vector3f& KdTree3f::point(size_t i) const { return impl_->input[i]; }

void KdTree3f::SetSearchRadius(double r_m) {
  // Slightly above r^2: a neighbour at exactly r stays in, as without a radius.
  impl_->bound2 =
      r_m > 0 ? static_cast<float>(r_m * r_m * (1 + 1e-5)) : std::numeric_limits<float>::max();
}

int KdTree3f::Knn(const Eigen::Vector3f& q, int k, uint32_t* idx, float* dist2) const {
  const Impl& m = *impl_;
  if (m.nodes.empty() || k <= 0) return 0;
  BoundedKnn res(static_cast<size_t>(k), idx, dist2, m.bound2);
  // Distance of q to the root box (nanoflann computeInitialDistances).
  float dists[3] = {0, 0, 0}, d2 = 0;
  for (int d = 0; d < 3; ++d) {
    if (q[d] < m.root_box[d].low) {
      dists[d] = (q[d] - m.root_box[d].low) * (q[d] - m.root_box[d].low);
      d2 += dists[d];
    }
    if (q[d] > m.root_box[d].high) {
      dists[d] = (q[d] - m.root_box[d].high) * (q[d] - m.root_box[d].high);
      d2 += dists[d];
    }
  }
  m.Search(res, q.data(), 0, d2, dists);
  const int n = static_cast<int>(res.size());
  for (int j = 0; j < n; ++j) idx[j] = m.index[idx[j]];
  return n;
}

}  // namespace p3::lidar
