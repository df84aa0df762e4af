// Free-space test of the current sweep against earlier sweeps, per-cluster vote (dynamic.h).
#include "p3/lidar/dynamic.h"

#include <algorithm>
#include <cmath>

#include "p3/lidar/covariance.h"

namespace p3::lidar {

SweepMotion::SweepMotion(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d w = LogSO3(T.linear()), v = T.translation();
  for (int k = 0; k <= kSteps; ++k) {
    const double s = 2.0 * k / kSteps;
    R_[k] = ExpSO3(s * w).cast<float>();
    t_[k] = (s * v).cast<float>();
  }
}

bool DynamicFilter::MakeRef(const RangeImage& img, const Eigen::Isometry3d& T_map_start,
                            const Eigen::Isometry3d& T_interval, double dt_s, Ref* out) {
  if (img.rows < 2 || img.cols < 2 || !(dt_s > 0)) return false;
  Ref& ref = *out;
  ref.rows = img.rows;
  ref.cols = img.cols;
  ref.tan_elev.clear();
  for (int r = 0; r < img.rows && r < static_cast<int>(img.ring_elev_deg.size()); ++r)
    ref.tan_elev.push_back(static_cast<float>(std::tan(img.ring_elev_deg[r] * M_PI / 180.0)));
  if (static_cast<int>(ref.tan_elev.size()) != img.rows ||
      !std::is_sorted(ref.tan_elev.begin(), ref.tan_elev.end()))
    return false;  // rings not in elevation order: no row lookup
  ref.range = img.range;
  // Firing time of each column (first return in it), carried over empty columns.
  ref.col_s.assign(img.cols, -1.f);
  for (int c = 0; c < img.cols; ++c)
    for (int r = 0; r < img.rows; ++r)
      if (img.range[img.idx(r, c)] >= 0) {
        ref.col_s[c] = static_cast<float>(img.time_s[img.idx(r, c)] / dt_s);
        break;
      }
  float last = 0.f;
  for (int pass = 0; pass < 2; ++pass)
    for (int c = 0; c < img.cols; ++c) {
      if (ref.col_s[c] >= 0 && pass == 0) last = ref.col_s[c];
      if (ref.col_s[c] < 0 && pass == 1) ref.col_s[c] = last;
      if (pass == 1 && ref.col_s[c] >= 0) last = ref.col_s[c];
    }
  ref.T_start_map = T_map_start.inverse().cast<float>();
  ref.motion = SweepMotion(T_interval);
  ref.dt_s = static_cast<float>(dt_s);
  return true;
}

void DynamicFilter::AddReference(const RangeImage& img, const Eigen::Isometry3d& T_map_start,
                                 const Eigen::Isometry3d& T_interval, double dt_s) {
  Ref ref;
  if (!p_.enabled || !MakeRef(img, T_map_start, T_interval, dt_s, &ref)) return;
  refs_.push_front(std::move(ref));
  while (static_cast<int>(refs_.size()) > std::max(p_.lag_short, p_.lag_long)) refs_.pop_back();
}

void DynamicFilter::CountFree(const Ref& ref, const RangeImage& img,
                              const std::vector<int32_t>& labels,
                              const Eigen::Isometry3d& T_map_start,
                              const Eigen::Isometry3d& T_interval, double dt_s, uint64_t* tested,
                              uint64_t* free) const {
  const SweepMotion motion(T_interval);
  const Eigen::Isometry3f T = T_map_start.cast<float>();
  const float inv_dt = static_cast<float>(1.0 / dt_s);
  const float max_r = static_cast<float>(p_.max_range_m);
  const float margin = static_cast<float>(p_.margin_m);
  const std::vector<uint8_t> candidate = Candidates(img, labels);
  for (size_t k = 0; k < labels.size(); ++k) {
    if (labels[k] < 3 || candidate[labels[k]] || img.range[k] > max_r) continue;
    const float s = img.time_s[k] * inv_dt;
    const Eigen::Vector3f q_map = T * (motion.R(s) * img.xyz[k] + motion.t(s));
    ++*tested;
    *free += Classify(ref, q_map, margin) == Seen::kFree;
  }
}

FreeSpaceCount DynamicFilter::CountInFreeSpace(const RangeImage& first,
                                               const std::vector<int32_t>& first_labels,
                                               const RangeImage& second,
                                               const std::vector<int32_t>& second_labels,
                                               const Eigen::Isometry3d& T_first_second,
                                               double dt_s) const {
  FreeSpaceCount n;
  Ref a, b;
  if (!p_.enabled || !(dt_s > 0) ||
      !MakeRef(first, Eigen::Isometry3d::Identity(), T_first_second, dt_s, &a) ||
      !MakeRef(second, T_first_second, T_first_second, dt_s, &b))
    return n;
  CountFree(a, second, second_labels, T_first_second, T_first_second, dt_s, &n.tested, &n.free);
  CountFree(b, first, first_labels, Eigen::Isometry3d::Identity(), T_first_second, dt_s, &n.tested,
            &n.free);
  return n;
}

DynamicFilter::Seen DynamicFilter::Classify(const Ref& ref, const Eigen::Vector3f& q_map,
                                            float margin_m) const {
  constexpr float kTwoPi = 2 * static_cast<float>(M_PI), kPi = static_cast<float>(M_PI);
  const Eigen::Vector3f q0 = ref.T_start_map * q_map;
  const int col0 = std::clamp(
      static_cast<int>((FastAtan2(q0.y(), q0.x()) + kPi) / kTwoPi * static_cast<float>(ref.cols)),
      0, ref.cols - 1);
  const float s = ref.col_s[col0];
  const Eigen::Vector3f q = ref.motion.R(s).transpose() * (q0 - ref.motion.t(s));
  const float rho = std::sqrt(q.x() * q.x() + q.y() * q.y()), d = q.norm();
  if (!(rho > 0.5f)) return Seen::kUnknown;
  const float tan_e = q.z() / rho;
  const int r_hi = static_cast<int>(
      std::lower_bound(ref.tan_elev.begin(), ref.tan_elev.end(), tan_e) - ref.tan_elev.begin());
  if (r_hi <= 0 || r_hi >= ref.rows) return Seen::kUnknown;  // outside the vertical field of view
  const float fc = (FastAtan2(q.y(), q.x()) + kPi) / kTwoPi * static_cast<float>(ref.cols) - 0.5f;
  const int c_lo = static_cast<int>(std::floor(fc));
  const float tolerance = margin_m + static_cast<float>(p_.margin_per_m) * d;
  const int w = std::max(0, p_.azimuth_halo);
  bool free = true;
  for (int r : {r_hi - 1, r_hi})
    for (int k = c_lo - w; k <= c_lo + 1 + w; ++k) {
      const int c = (k % ref.cols + ref.cols) % ref.cols;
      const float range = ref.range[r * ref.cols + c];
      if (range >= 0 && std::abs(range - d) <= tolerance) return Seen::kSeen;
      if (range < 0 || range <= d + tolerance) free = false;  // empty, or it ends before q
    }
  return free ? Seen::kFree : Seen::kUnknown;
}

std::vector<uint8_t> DynamicFilter::Candidates(const RangeImage& img,
                                               const std::vector<int32_t>& L) const {
  int32_t max_label = 0;
  for (int32_t l : L) max_label = std::max(max_label, l);
  // Bounding box of every cluster (sensor frame): only vehicle-sized ones are candidates.
  const size_t n_lab = static_cast<size_t>(std::max(max_label, 2)) + 1;
  std::vector<Eigen::Vector3f> lo(n_lab, Eigen::Vector3f::Constant(1e9f)),
      hi(n_lab, Eigen::Vector3f::Constant(-1e9f));
  for (size_t k = 0; k < L.size(); ++k)
    if (L[k] >= 3) {
      lo[L[k]] = lo[L[k]].cwiseMin(img.xyz[k]);
      hi[L[k]] = hi[L[k]].cwiseMax(img.xyz[k]);
    }
  std::vector<uint8_t> candidate(n_lab, 0);
  for (size_t l = 3; l < n_lab; ++l) {
    const Eigen::Vector3f e = hi[l] - lo[l];
    candidate[l] = e.x() >= 0 && e.x() <= p_.max_extent_m && e.y() <= p_.max_extent_m &&
                   e.z() <= p_.max_height_m;
  }
  return candidate;
}

uint64_t DynamicFilter::SetAsideCandidates(const RangeImage& img, std::vector<int32_t>* labels,
                                           std::vector<uint8_t>* dynamic) const {
  std::vector<int32_t>& L = *labels;
  dynamic->assign(L.size(), 0);
  if (!p_.enabled) return 0;
  const std::vector<uint8_t> candidate = Candidates(img, L);
  uint64_t n = 0;
  for (size_t k = 0; k < L.size(); ++k)
    if (L[k] >= 3 && candidate[L[k]]) {
      (*dynamic)[k] = 1;
      L[k] = kLabelClutter;
      ++n;
    }
  return n;
}

void DynamicFilter::Detect(const RangeImage& img, const Eigen::Isometry3d& T_map_start,
                           const Eigen::Isometry3d& T_interval, double dt_s, double step_sigma_m,
                           std::vector<int32_t>* labels, std::vector<uint8_t>* dynamic,
                           ScanCounters* c) const {
  std::vector<int32_t>& L = *labels;
  dynamic->assign(L.size(), 0);
  if (!p_.enabled || refs_.empty() || !(dt_s > 0)) return;
  // The reference sweeps lag_short and lag_long scans back (the oldest kept ones at the start).
  std::vector<std::pair<const Ref*, float>> refs;  // with its margin
  for (int lag : {p_.lag_short, p_.lag_long}) {
    const size_t k = std::min<size_t>(std::max(1, lag), refs_.size());
    const Ref* r = &refs_[k - 1];
    const float margin =
        static_cast<float>(p_.margin_m + 3.0 * step_sigma_m * std::sqrt(static_cast<double>(k)));
    if (refs.empty() || refs.back().first != r) refs.emplace_back(r, margin);
  }
  int32_t max_label = 0;
  for (int32_t l : L) max_label = std::max(max_label, l);
  if (max_label < 3) return;
  const size_t n_lab = static_cast<size_t>(max_label) + 1;
  const std::vector<uint8_t> candidate = Candidates(img, L);
  const SweepMotion motion(T_interval);
  const Eigen::Isometry3f T = T_map_start.cast<float>();
  const float inv_dt = static_cast<float>(1.0 / dt_s);
  const float max_r = static_cast<float>(p_.max_range_m);
  std::vector<uint32_t> tested(n_lab, 0), votes(n_lab, 0), seen(n_lab, 0);
  const Ref* evidence = refs.back().first;  // the lag_long sweep (static evidence)
  for (size_t k = 0; k < L.size(); ++k) {
    const int32_t l = L[k];
    if (l < 3 || !candidate[l] || img.range[k] > max_r) continue;
    const float s = img.time_s[k] * inv_dt;
    const Eigen::Vector3f q_map = T * (motion.R(s) * img.xyz[k] + motion.t(s));
    ++tested[l];
    for (const auto& [r, margin] : refs) {
      const Seen v = Classify(*r, q_map, margin);
      if (v == Seen::kFree) {
        ++votes[l];
        break;
      }
      if (v == Seen::kSeen && r == evidence) ++seen[l];
    }
  }
  // In a turn the structure past the corner comes into view within the last second (no
  // evidence from the earlier sweep) where the constant-velocity prediction is least sure (the
  // turn's end): the evidence rule is suspended while the predicted step turns more than
  // evidence_max_turn_rad.
  const bool evidence_rule =
      p_.require_static_evidence &&
      Eigen::AngleAxisd(T_interval.linear()).angle() <= p_.evidence_max_turn_rad;
  std::vector<uint8_t> moving(n_lab, 0);
  for (size_t l = 3; l < n_lab; ++l) {
    c->dynamic_tested += tested[l];
    c->dynamic_in_free_space += votes[l];
    moving[l] = votes[l] >= static_cast<uint32_t>(std::max(1, p_.min_votes)) &&
                votes[l] >= p_.min_vote_fraction * tested[l];
    c->dynamic_clusters += moving[l];
    if (evidence_rule && !moving[l] && tested[l] > 0 &&
        seen[l] < p_.min_seen_fraction * tested[l]) {
      moving[l] = 1;  // no evidence of being static: set aside like a moving one
      ++c->unconfirmed_clusters;
    }
  }
  for (size_t k = 0; k < L.size(); ++k)
    if (L[k] >= 3 && moving[L[k]]) {
      (*dynamic)[k] = 1;
      L[k] = kLabelClutter;
      ++c->dynamic_points;
    }
}

}  // namespace p3::lidar
