// Edge and planar features by curvature (LOAM / LeGO-LOAM calculateSmoothness,
// markOccludedPoints, extractFeatures).
#include <algorithm>
#include <cmath>

#include "p3/lidar/preprocess.h"

namespace p3::lidar {
namespace {

// The segmented cloud: kept cells row by row, compacted (LeGO-LOAM segMsg). Kept per thread
// between scans (the arrays only grow), n = used length.
struct SegCloud {
  int n = 0;
  std::vector<Eigen::Vector3f> xyz;
  std::vector<float> range, curv, time;
  std::vector<int> col;
  std::vector<uint8_t> ground, picked;
  std::vector<int8_t> label;  // 1 edge, -1 flat
  std::vector<int> row_start, row_end;
  std::vector<int> cand;  // candidates of one sector
  std::vector<uint8_t> saved_picked;
  PointVec less_flat;
  std::vector<float> less_flat_t;
};

template <typename T>
void Grow(std::vector<T>* v, size_t n) {
  if (v->size() < n) v->resize(n);
}

void BuildSegCloud(const RangeImage& img, const std::vector<int32_t>& labels, SegCloud* s) {
  const size_t cells = img.range.size();
  Grow(&s->xyz, cells);
  Grow(&s->range, cells);
  Grow(&s->time, cells);
  Grow(&s->col, cells);
  Grow(&s->ground, cells);
  s->row_start.clear();
  s->row_end.clear();
  int m = 0;
  for (int r = 0; r < img.rows; ++r) {
    s->row_start.push_back(m + 5);
    for (int c = 0; c < img.cols; ++c) {
      const int k = img.idx(r, c);
      const int32_t l = labels[k];
      if (img.range[k] < 0 || (l != kLabelGround && l < 3)) continue;
      // LeGO-LOAM keeps one ground return in five (planes stay well sampled).
      if (l == kLabelGround && c % 5 != 0 && c > 5 && c < img.cols - 5) continue;
      s->xyz[m] = img.xyz[k];
      s->range[m] = img.range[k];
      s->time[m] = img.time_s[k];
      s->col[m] = c;
      s->ground[m] = l == kLabelGround;
      ++m;
    }
    s->row_end.push_back(m - 6);
  }
  s->n = m;
  Grow(&s->curv, m);
  Grow(&s->picked, m);
  Grow(&s->label, m);
  std::fill_n(s->curv.begin(), m, 0.f);
  std::fill_n(s->picked.begin(), m, 0);
  std::fill_n(s->label.begin(), m, 0);
}

void Smoothness(SegCloud* s) {
  const int n = s->n;
  const float* r = s->range.data();
  float* curv = s->curv.data();
  for (int i = 5; i + 5 < n; ++i) {
    float d = -10.f * r[i];
    for (int k = 1; k <= 5; ++k) d += r[i - k] + r[i + k];
    curv[i] = d * d;
  }
}

// Occluded and parallel-beam returns are not features (LOAM section V-A).
void MarkUnstable(SegCloud* s) {
  const int n = s->n;
  const float* range = s->range.data();
  const int* col = s->col.data();
  uint8_t* picked = s->picked.data();
  for (int i = 5; i + 6 < n; ++i) {
    const float d1 = range[i], d2 = range[i + 1];
    if (std::abs(col[i + 1] - col[i]) < 10) {
      if (d1 - d2 > 0.3f)
        for (int k = 0; k <= 5; ++k) picked[i - k] = 1;
      else if (d2 - d1 > 0.3f)
        for (int k = 1; k <= 6; ++k) picked[i + k] = 1;
    }
    const float dl = std::fabs(range[i - 1] - range[i]);
    const float dr = std::fabs(range[i + 1] - range[i]);
    if (dl > 0.02f * range[i] && dr > 0.02f * range[i]) picked[i] = 1;
  }
}

void PickNeighbours(SegCloud* s, int i) {
  const int n = s->n;
  for (int dir = -1; dir <= 1; dir += 2)
    for (int k = 1; k <= 5; ++k) {
      const int j = i + dir * k;
      if (j < 0 || j >= n || std::abs(s->col[j] - s->col[j - dir]) > 10) break;
      s->picked[j] = 1;
    }
}

// Visits cand in the order of cmp (strict weak order), `chunk` at a time by partial sorting,
// until visit returns false. Returns false if two visited candidates, or the last visited one
// and a later one, compare equal: their order, hence the result, may then differ from that of
// a full std::sort.
template <typename Cmp, typename Visit>
bool VisitInOrder(std::vector<int>* cand, Cmp cmp, Visit visit) {
  constexpr size_t kChunk = 16;
  std::vector<int>& c = *cand;
  if (c.empty()) return true;
  size_t k = 0;
  bool more = true;
  while (more && k < c.size()) {
    const size_t m = std::min(c.size(), k + kChunk);
    if (m < c.size()) std::nth_element(c.begin() + k, c.begin() + m, c.end(), cmp);
    std::sort(c.begin() + k, c.begin() + m, cmp);
    for (; k < m; ++k) {
      if (k > 0 && !cmp(c[k - 1], c[k])) return false;  // tie in the visited prefix
      if (!visit(c[k])) {
        more = false;
        break;
      }
    }
  }
  if (k == c.size()) --k;  // all visited: k = last one
  for (size_t j = k + 1; j < c.size(); ++j)
    if (!cmp(c[k], c[j])) return false;  // the last visited ties with a later one
  return true;
}

void TakeEdge(SegCloud* s, int i, int edges, const LidarParams& p, FeatureSet* f) {
  if (edges <= p.sharp_per_sector) {
    f->sharp.push_back(s->xyz[i]);
    f->sharp_t.push_back(s->time[i]);
  }
  f->less_sharp.push_back(s->xyz[i]);
  f->less_sharp_t.push_back(s->time[i]);
  s->label[i] = 1;
  s->picked[i] = 1;
  PickNeighbours(s, i);
}

void TakeFlat(SegCloud* s, int i, FeatureSet* f) {
  f->flat.push_back(s->xyz[i]);
  f->flat_t.push_back(s->time[i]);
  s->label[i] = -1;
  s->picked[i] = 1;
  PickNeighbours(s, i);
}

// Per sector [a, b]: the sharpest returns are edges, the flattest planar (LOAM section V-A), in
// the order of one std::sort of the sector by curvature (ties as std::sort leaves them).
void SectorSorted(SegCloud* s, int a, int b, const LidarParams& p, FeatureSet* f) {
  std::vector<int>& order = s->cand;
  order.resize(b - a + 1);
  for (int i = a; i <= b; ++i) order[i - a] = i;
  std::sort(order.begin(), order.end(), [&](int x, int y) { return s->curv[x] < s->curv[y]; });
  int edges = 0;
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const int i = *it;
    if (s->picked[i] || s->ground[i] || s->curv[i] <= p.edge_threshold) continue;
    if (++edges > p.less_sharp_per_sector) break;
    TakeEdge(s, i, edges, p, f);
  }
  int flats = 0;
  for (int i : order) {
    if (s->picked[i] || s->curv[i] >= p.surf_threshold) continue;
    TakeFlat(s, i, f);
    if (++flats >= p.flat_per_sector) break;
  }
}

// The same selection from the candidates only, by partial sorting; false (state to be restored
// by the caller) when a curvature tie makes the order ambiguous.
bool SectorFast(SegCloud* s, int a, int b, const LidarParams& p, FeatureSet* f) {
  const float* curv = s->curv.data();
  std::vector<int>& cand = s->cand;
  cand.clear();
  for (int i = a; i <= b; ++i)
    if (!s->picked[i] && !s->ground[i] && curv[i] > p.edge_threshold) cand.push_back(i);
  int edges = 0;
  auto edge = [&](int i) {
    if (s->picked[i]) return true;
    if (++edges > p.less_sharp_per_sector) return false;
    TakeEdge(s, i, edges, p, f);
    return true;
  };
  if (!VisitInOrder(
          &cand, [&](int x, int y) { return curv[x] > curv[y]; }, edge))
    return false;
  cand.clear();
  for (int i = a; i <= b; ++i)
    if (!s->picked[i] && curv[i] < p.surf_threshold) cand.push_back(i);
  int flats = 0;
  auto flat = [&](int i) {
    if (s->picked[i]) return true;
    TakeFlat(s, i, f);
    return ++flats < p.flat_per_sector;
  };
  return VisitInOrder(
      &cand, [&](int x, int y) { return curv[x] < curv[y]; }, flat);
}

void SectorFeatures(SegCloud* s, int a, int b, const LidarParams& p, FeatureSet* f) {
  // PickNeighbours touches at most 5 returns beyond the sector.
  const int lo = std::max(0, a - 5), hi = std::min(s->n - 1, b + 5);
  s->saved_picked.assign(s->picked.begin() + lo, s->picked.begin() + hi + 1);
  const size_t n_sharp = f->sharp.size(), n_less = f->less_sharp.size(), n_flat = f->flat.size();
  if (SectorFast(s, a, b, p, f)) return;
  std::copy(s->saved_picked.begin(), s->saved_picked.end(), s->picked.begin() + lo);
  std::fill(s->label.begin() + a, s->label.begin() + b + 1, 0);
  f->sharp.resize(n_sharp);
  f->sharp_t.resize(n_sharp);
  f->less_sharp.resize(n_less);
  f->less_sharp_t.resize(n_less);
  f->flat.resize(n_flat);
  f->flat_t.resize(n_flat);
  SectorSorted(s, a, b, p, f);
}

}  // namespace

FeatureSet ExtractFeatures(const RangeImage& img, const std::vector<int32_t>& labels,
                           const LidarParams& p, ScanCounters* c) {
  thread_local SegCloud s;
  BuildSegCloud(img, labels, &s);
  Smoothness(&s);
  MarkUnstable(&s);
  FeatureSet f;
  PointVec& less_flat = s.less_flat;
  std::vector<float>& less_flat_t = s.less_flat_t;
  less_flat.clear();
  less_flat_t.clear();
  const int sectors = std::max(1, p.feature_sectors);
  for (int r = 0; r < img.rows; ++r) {
    const int a0 = s.row_start[r], b0 = s.row_end[r];
    if (b0 - a0 < sectors) continue;
    for (int j = 0; j < sectors; ++j) {
      const int a = a0 + (b0 - a0) * j / sectors;
      const int b = a0 + (b0 - a0) * (j + 1) / sectors - 1;
      if (b > a) SectorFeatures(&s, a, b, p, &f);
    }
    for (int i = a0; i <= b0; ++i)
      if (s.label[i] <= 0) {
        less_flat.push_back(s.xyz[i]);
        less_flat_t.push_back(s.time[i]);
      }
  }
  const std::vector<uint32_t> keep = VoxelDownsampleIndices(less_flat, p.less_flat_voxel_m);
  f.less_flat.reserve(keep.size());
  f.less_flat_t.reserve(keep.size());
  for (uint32_t i : keep) {
    f.less_flat.push_back(less_flat[i]);
    f.less_flat_t.push_back(less_flat_t[i]);
  }
  c->edge_features = f.less_sharp.size();
  c->surf_features = f.less_flat.size();
  return f;
}

}  // namespace p3::lidar
