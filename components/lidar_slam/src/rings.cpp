// Ring assignment and range-image projection (LeGO-LOAM projectPointCloud).
#include <algorithm>
#include <cmath>
#include <limits>

#include "p3/lidar/preprocess.h"

namespace p3::lidar {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// x mod y for 0 <= x < 64 y (else std::fmod): equal to std::fmod, since x - n y is exact in
// double for floats of this range (checked for every float x in [0, 70) with y = 2 pi).
inline float FmodPos(float x, float y) {
  const double xd = x, yd = y;
  if (!(xd >= 0 && xd < 64 * yd)) return std::fmod(x, y);
  double r = xd - std::floor(xd / yd) * yd;
  if (r < 0)
    r += yd;
  else if (r >= yd)
    r -= yd;
  return static_cast<float>(r);
}

// Elevation [deg], azimuth [rad] and range [m] of every return, computed once (NaN when not
// finite). usable: finite and within [min_range_m, max_range_m].
struct Polar {
  std::vector<float> el_deg, az, range;
  std::vector<uint8_t> usable;
};

// Smallest float >= v and largest float <= v: float comparisons equal to the double ones.
float FloatAtLeast(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}
float FloatAtMost(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) > v) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

void ComputePolar(const LidarScan& scan, const LidarParams& p, Polar* a) {
  const size_t n = scan.points.size();
  a->el_deg.resize(n);
  a->az.resize(n);
  a->range.resize(n);
  a->usable.resize(n);
  const float lo = FloatAtLeast(p.min_range_m), hi = FloatAtMost(p.max_range_m);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const PointXYZIRT* q = scan.points.data();
  for (size_t i = 0; i < n; ++i) {
    const float x = q[i].x, y = q[i].y, z = q[i].z;
    const bool finite = (x - x) + (y - y) + (z - z) == 0.f;  // no NaN or inf
    const float h2 = x * x + y * y;
    const float r = std::sqrt(h2 + z * z);
    a->usable[i] = finite && r >= lo && r <= hi;
    a->el_deg[i] = finite ? FastAtan2(z, std::sqrt(h2)) * static_cast<float>(kRadToDeg) : nan;
    a->az[i] = finite ? FastAtan2(y, x) : nan;
    a->range[i] = r;
  }
}

Polar ComputePolar(const LidarScan& scan, const LidarParams& p) {
  Polar a;
  ComputePolar(scan, p, &a);
  return a;
}

std::vector<double> Uniform(double lo, double hi, int n) {
  std::vector<double> e(n);
  for (int i = 0; i < n; ++i) e[i] = n > 1 ? lo + (hi - lo) * i / (n - 1) : lo;
  return e;
}

// Nominal beam elevations, ascending.
std::vector<double> ModelElevations(SensorModel m, const LidarParams& p) {
  switch (m) {
    case SensorModel::kVlp16:
      return Uniform(-15.0, 15.0, 16);
    case SensorModel::kHdl32:
      return Uniform(-30.67, 10.67, 32);
    case SensorModel::kHdl64: {  // HDL-64E S2 manual: two blocks of 32 lasers
      std::vector<double> e = Uniform(-24.33, -8.83, 32);
      std::vector<double> up = Uniform(-8.33, 2.0, 32);
      e.insert(e.end(), up.begin(), up.end());
      return e;
    }
    default:
      return Uniform(p.uniform_min_elev_deg, p.uniform_max_elev_deg, std::max(1, p.uniform_rings));
  }
}

// Chooses a model from the elevation span of the returns (robust 0.5 / 99.5 percentiles).
SensorModel GuessModel(const LidarScan& scan, const Polar& pol, double* lo, double* hi) {
  std::vector<float> el;
  el.reserve(scan.points.size());
  // Every 7th return: 7 is prime to every ring count, so all rings are sampled.
  for (size_t i = 0; i < scan.points.size(); i += 7)
    if (pol.usable[i]) el.push_back(pol.el_deg[i]);
  if (el.size() < 10) return SensorModel::kUniform;
  const size_t k = el.size() / 200;
  std::nth_element(el.begin(), el.begin() + k, el.end());
  *lo = el[k];
  std::nth_element(el.begin(), el.end() - 1 - k, el.end());
  *hi = el[el.size() - 1 - k];
  // A model fits when its bottom beam is seen (+-1 deg) and no return lies above its top beam
  // (+1 deg). The top beams may see little or nothing (open sky): in an open street the 99.5th
  // percentile of an HDL-32E sweep falls one beam low (9.33 deg), and a required top match
  // made such sweeps a 64-ring uniform model (no ground found, track lost).
  auto fits = [&](double bottom, double top) {
    return std::fabs(*lo - bottom) < 1.0 && *hi < top + 1.0 && *hi > 0.5 * (bottom + top);
  };
  if (scan.ring_count == 16 || fits(-15, 15)) return SensorModel::kVlp16;
  if (scan.ring_count == 32 || fits(-30.67, 10.67)) return SensorModel::kHdl32;
  if (scan.ring_count == 64 || (*lo > -26.5 && *lo < -22.5 && *hi > 0.0 && *hi < 5.0))
    return SensorModel::kHdl64;
  return SensorModel::kUniform;
}

// Rank ring ids by mean elevation so that row 0 is the lowest beam.
void RankByElevation(const Polar& pol, RingAssignment* a) {
  int max_id = -1;
  for (size_t i = 0; i < a->ring.size(); ++i)
    if (pol.usable[i] && a->ring[i] >= 0 && a->ring[i] < 4096)
      max_id = std::max(max_id, a->ring[i]);
  std::vector<double> sum(max_id + 1, 0.0);
  std::vector<int> cnt(max_id + 1, 0);
  for (size_t i = 0; i < a->ring.size(); ++i) {
    const int r = a->ring[i];
    if (!pol.usable[i] || r < 0 || r > max_id) continue;
    sum[r] += pol.el_deg[i];
    cnt[r]++;
  }
  std::vector<std::pair<double, int>> order;  // (mean elevation, id)
  for (int r = 0; r <= max_id; ++r)
    if (cnt[r] > 0) order.push_back({sum[r] / cnt[r], r});
  std::sort(order.begin(), order.end());
  std::vector<int> rank(max_id + 1, -1);
  a->ring_elev_deg.clear();
  for (size_t k = 0; k < order.size(); ++k) {
    rank[order[k].second] = static_cast<int>(k);
    a->ring_elev_deg.push_back(order[k].first);
  }
  for (int& r : a->ring) r = (r >= 0 && r <= max_id) ? rank[r] : -1;
  a->rings = static_cast<int>(order.size());
}

// KITTI-style sweep order: a new ring starts where the azimuth passes from quadrant 4 to 1
// (counter-clockwise) or 1 to 4 (clockwise). Both directions are counted in one pass.
bool RingsFromOrder(const LidarScan& scan, const Polar& pol, RingAssignment* a) {
  const size_t np = scan.points.size();
  const float* az = pol.az.data();
  int turns[2] = {0, 0};  // ccw, cw
  double prev = 0;
  bool have_prev = false;
  for (size_t i = 0; i < np; ++i) {
    if (std::isnan(az[i])) continue;  // not finite
    const double cur = az[i];
    if (have_prev) {
      turns[0] += prev < 0 && prev > -M_PI_2 && cur >= 0 && cur < M_PI_2;
      turns[1] += prev >= 0 && prev < M_PI_2 && cur < 0 && cur > -M_PI_2;
    }
    prev = cur;
    have_prev = true;
  }
  for (int dir = 0; dir < 2; ++dir) {
    const int n = turns[dir] + 1;
    const bool expected =
        scan.ring_count > 0 ? n == scan.ring_count : (n == 16 || n == 32 || n == 64 || n == 128);
    if (!expected || np / n <= 200) continue;
    a->ring.assign(np, -1);
    int r = 0;
    have_prev = false;
    for (size_t i = 0; i < np; ++i) {
      if (std::isnan(az[i])) continue;
      const double cur = az[i];
      if (have_prev) {
        const bool ccw = prev < 0 && prev > -M_PI_2 && cur >= 0 && cur < M_PI_2;
        const bool cw = prev >= 0 && prev < M_PI_2 && cur < 0 && cur > -M_PI_2;
        if ((dir == 0 && ccw) || (dir == 1 && cw)) ++r;
      }
      prev = cur;
      have_prev = true;
      a->ring[i] = r;
    }
    a->rings = n;
    return true;
  }
  return false;
}

// Nearest of the sorted elevations el within gap: std::lower_bound in O(1) from a table of
// the lower_bound of cell starts (cells narrower than the smallest spacing) and exact steps,
// without branches on the (unpredictable) side of the beam a return falls.
class NearestElevation {
 public:
  NearestElevation(const std::vector<double>& el, double gap) : n_(el.size()), gap_(gap) {
    pad_.reserve(n_ + 2);  // pad_[k] = el[k - 1], with -inf and +inf at the ends
    pad_.push_back(-std::numeric_limits<double>::infinity());
    pad_.insert(pad_.end(), el.begin(), el.end());
    pad_.push_back(std::numeric_limits<double>::infinity());
    double spacing = std::numeric_limits<double>::infinity();
    for (size_t k = 1; k < el.size(); ++k) spacing = std::min(spacing, el[k] - el[k - 1]);
    if (el.size() < 2 || !(spacing > 0) || !std::isfinite(spacing)) return;
    h_ = spacing / 2;
    lo_ = el.front() - 4 * h_;
    const double cells = (el.back() - el.front()) / h_ + 8;
    if (cells > 65536) return;
    table_.resize(static_cast<size_t>(cells) + 1);
    for (size_t c = 0; c < table_.size(); ++c)
      table_[c] =
          static_cast<int>(std::lower_bound(el.begin(), el.end(), lo_ + c * h_) - el.begin());
  }
  // Index of the nearest elevation (the lower one on ties), -1 if farther than gap.
  int operator()(double e) const {
    const double* el = pad_.data() + 1;  // el[-1] = -inf, el[n] = +inf
    int k;
    if (table_.empty()) {
      k = static_cast<int>(std::lower_bound(el, el + n_, e) - el);
    } else {
      const double c = std::clamp(std::floor((e - lo_) / h_), 0.0, double(table_.size() - 1));
      k = table_[static_cast<size_t>(c)];
      k -= el[k - 1] >= e;
      k += el[k] < e;
      while (k > 0 && el[k - 1] >= e) --k;  // (not taken unless rounding put e a cell off)
      while (k < n_ && el[k] < e) ++k;
    }
    k -= e - el[k - 1] < el[k] - e;  // also when k = n; never when k = 0
    return std::fabs(e - el[k]) <= gap_ ? k : -1;
  }

 private:
  int n_;
  double gap_, h_ = 0, lo_ = 0;
  std::vector<double> pad_;
  std::vector<int> table_;
};

void RingsFromElevation(const LidarScan& scan, const LidarParams& p, const Polar& pol,
                        RingAssignment* a) {
  double lo = p.uniform_min_elev_deg, hi = p.uniform_max_elev_deg;
  SensorModel m = p.sensor;
  if (m == SensorModel::kAuto) m = GuessModel(scan, pol, &lo, &hi);
  LidarParams q = p;
  if (m == SensorModel::kUniform && p.sensor == SensorModel::kAuto) {
    q.uniform_min_elev_deg = lo;
    q.uniform_max_elev_deg = hi;
    q.uniform_rings = scan.ring_count > 0 ? scan.ring_count : p.uniform_rings;
  }
  const std::vector<double> el = ModelElevations(m, q);
  a->ring.assign(scan.points.size(), -1);
  const NearestElevation nearest(el, el.size() > 1 ? std::fabs(el[1] - el[0]) : 1.0);
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const double e = pol.el_deg[i];
    if (!std::isnan(e)) a->ring[i] = nearest(e);  // NaN: not finite
  }
  a->rings = static_cast<int>(el.size());
  a->ring_elev_deg = el;
  a->method = m == SensorModel::kVlp16   ? "elevation:vlp16"
              : m == SensorModel::kHdl32 ? "elevation:hdl32"
              : m == SensorModel::kHdl64 ? "elevation:hdl64"
                                         : "elevation:uniform";
}

RingAssignment AssignRingsImpl(const LidarScan& scan, const LidarParams& p, const Polar& pol) {
  RingAssignment a;
  if (scan.has_ring) {
    a.ring.resize(scan.points.size());
    for (size_t i = 0; i < scan.points.size(); ++i) a.ring[i] = scan.points[i].ring;
    RankByElevation(pol, &a);
    a.method = "ring-field";
  } else if (p.sensor == SensorModel::kAuto && RingsFromOrder(scan, pol, &a)) {
    RankByElevation(pol, &a);
    a.method = "sweep-order";
  } else {
    RingsFromElevation(scan, p, pol, &a);
  }
  return a;
}

// Per-point time of a spinning LiDAR from its azimuth, as a fraction of the period from the
// sweep's start, in the spin direction found from the order of the returns.
// A cloud in firing order (consecutive returns change ring, as every column fires the rings in
// turn) has one start for all rings, the first return's azimuth (LOAM scanRegistration's
// startOri), and its cloud index stands in for time to resolve the wrap: of f, f - 1, f + 1 the
// one closest to the index fraction. A ring that sees nothing at the start (open sky) or has a
// long gap keeps its true times that way. A cloud ordered ring by ring (KITTI) has no such
// index: each ring is timed from its own first return, points past the start again (overlap)
// or just before the first return folded per ring.
void AzimuthTimes(const LidarScan& scan, const Polar& pol, const RingAssignment& a, double period_s,
                  std::vector<float>* times) {
  const int R = std::max(a.rings, 1);
  std::vector<float>& t = *times;
  t.assign(scan.points.size(), 0.f);
  std::vector<float> start(R, 0.f), last(R, 0.f), max_frac(R, 0.f);
  std::vector<uint8_t> seen(R, 0);
  double turn = 0;  // sum of signed azimuth steps along each ring: < 0 = clockwise
  size_t usable = 0, ring_changes = 0;
  int prev_ring = -1;
  float first_az = 0.f;
  auto wrap = [](float d) { return d > M_PI ? d - 2 * M_PI : (d < -M_PI ? d + 2 * M_PI : d); };
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const int r = a.ring[i];
    if (r < 0 || r >= R || !pol.usable[i]) continue;
    if (usable++ == 0) first_az = pol.az[i];
    ring_changes += prev_ring >= 0 && r != prev_ring;
    prev_ring = r;
    if (seen[r]) turn += wrap(pol.az[i] - last[r]);
    last[r] = pol.az[i];
    seen[r] = 1;
  }
  const float dir = turn < 0 ? -1.f : 1.f;
  constexpr float kTwoPi = 2 * static_cast<float>(M_PI);
  if (usable > 1 && 2 * ring_changes > usable) {  // firing order
    size_t j = 0;
    for (size_t i = 0; i < scan.points.size(); ++i) {
      const int r = a.ring[i];
      if (r < 0 || r >= R || !pol.usable[i]) continue;
      const float f0 = FmodPos(dir * (pol.az[i] - first_az) + 2 * kTwoPi, kTwoPi) / kTwoPi;
      const float g = static_cast<float>(j++) / static_cast<float>(usable);
      float f = f0;
      if (std::fabs(f0 - 1.f - g) < std::fabs(f - g)) f = f0 - 1.f;
      if (std::fabs(f0 + 1.f - g) < std::fabs(f - g)) f = f0 + 1.f;
      t[i] = static_cast<float>(f * period_s);
    }
    return;
  }
  std::fill(seen.begin(), seen.end(), 0);
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const int r = a.ring[i];
    if (r < 0 || r >= R || !pol.usable[i]) continue;
    if (!seen[r]) {
      start[r] = pol.az[i];
      seen[r] = 1;
    }
    float d = dir * (pol.az[i] - start[r]);
    d = FmodPos(d + 4 * static_cast<float>(M_PI), 2 * static_cast<float>(M_PI));
    float f = d / (2 * static_cast<float>(M_PI));
    if (max_frac[r] > 0.5f && f < 0.25f)
      f += 1.f;  // past the start again (overlap)
    else if (max_frac[r] < 0.5f && f > 0.75f)
      f -= 1.f;  // just before the first return
    max_frac[r] = std::max(max_frac[r], f);
    t[i] = static_cast<float>(f * period_s);
  }
}

}  // namespace

RingAssignment AssignRings(const LidarScan& scan, const LidarParams& p) {
  return AssignRingsImpl(scan, p, ComputePolar(scan, p));
}

RangeImage ProjectScan(const LidarScan& scan, const LidarParams& p, ScanCounters* c) {
  RangeImage img;
  c->input_points = scan.points.size();
  thread_local Polar pol;  // kept between scans: no per-scan allocation
  ComputePolar(scan, p, &pol);
  const RingAssignment a = AssignRingsImpl(scan, p, pol);
  c->rings = a.rings;
  std::vector<int> per_ring(std::max(a.rings, 1), 0);
  for (size_t i = 0; i < scan.points.size(); ++i) {
    if (std::isnan(pol.az[i])) {
      c->nonfinite_points++;
    } else if (!pol.usable[i]) {
      c->out_of_range_points++;
    } else if (a.ring[i] < 0 || a.ring[i] >= a.rings) {
      c->bad_ring_points++;
    } else {
      per_ring[a.ring[i]]++;
    }
  }
  if (a.rings <= 0) return img;
  int cols = p.horizontal_bins;
  if (cols <= 0) {  // about one column per firing: 90th percentile of returns per ring
    std::sort(per_ring.begin(), per_ring.end());
    const int n90 = per_ring[per_ring.size() * 9 / 10];
    cols = std::clamp(static_cast<int>(std::lround(n90 / 8.0)) * 8, 360, 4096);
  }
  img.rows = a.rings;
  img.cols = cols;
  img.ring_elev_deg = a.ring_elev_deg;
  const size_t n = size_t(img.rows) * cols;
  img.range.assign(n, -1.f);
  img.xyz.assign(n, Eigen::Vector3f::Zero());
  img.time_s.assign(n, 0.f);
  img.cell_of_point.assign(scan.points.size(), -1);
  const bool az_time = !scan.has_time && p.azimuth_time;
  thread_local std::vector<float> est_t;
  if (az_time) AzimuthTimes(scan, pol, a, scan.scan_period_s, &est_t);
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const PointXYZIRT& q = scan.points[i];
    const int r = a.ring[i];
    if (r < 0 || r >= a.rings || !pol.usable[i]) continue;
    const double az = pol.az[i];  // [-pi, pi]
    int col = static_cast<int>((az + M_PI) / (2 * M_PI) * cols);
    col = std::clamp(col, 0, cols - 1);
    const int k = img.idx(r, col);
    const float range = pol.range[i];
    img.cell_of_point[i] = k;
    if (img.range[k] >= 0) {
      c->overwritten_points++;
      if (img.range[k] <= range) continue;
    } else {
      c->projected_points++;
    }
    img.range[k] = range;
    img.xyz[k] = Eigen::Vector3f(q.x, q.y, q.z);
    img.time_s[k] = az_time ? est_t[i] : scan.has_time && std::isfinite(q.time_s) ? q.time_s : 0.f;
  }
  return img;
}

}  // namespace p3::lidar
