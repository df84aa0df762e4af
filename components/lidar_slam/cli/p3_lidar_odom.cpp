// p3_lidar_odom [options] SCANS -o TRAJ.tum : LiDAR-only odometry and mapping over scan files.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "p3/lidar/evaluation.h"
#include "p3/lidar/io.h"
#include "p3/lidar/odometry.h"

namespace {

const char* kUsage =
    "usage: p3_lidar_odom [options] SCANS -o TRAJ.tum\n"
    "  SCANS            folder of .pcd/.bin scans (name order), a list file, or one scan\n"
    "  -o FILE          TUM trajectory (t x y z qx qy qz qw), first pose = identity\n"
    "  --cov FILE       pose covariances (t c00..c55), default TRAJ with .cov\n"
    "  --rel FILE       relative poses T_prev_cur as TUM lines, covariances in FILE.cov\n"
    "  --rate HZ        scan rate when files carry no times (default 10)\n"
    "  --t0 SECONDS     GPST seconds of the first scan (default 0)\n"
    "  --timing FILE    per-stage timing CSV\n"
    "  --sensor S       auto|vlp16|hdl32|hdl64 beam layout when there is no ring field\n"
    "  --cov-method M   hessian (Censi, default) | svd (paper Algorithm 1)\n"
    "  --no-mapping     scan-to-scan odometry only\n"
    "  --map-every N    scan-to-map every N scans (LeGO-LOAM: 3 at 10 Hz; default 1)\n"
    "  --no-azimuth-time  no per-point time from the azimuth when scans carry none (no deskew)\n"
    "  --no-drift-model   accumulate the raw relative covariances only (no drift noise)\n"
    "  --loop-closure   close loops over the keyframes (pose graph; poses jump when one closes)\n"
    "  --no-dynamic     keep returns on moving objects (no free-space rejection)\n"
    "  --no-motion-prior  registration alone (no constant-velocity prior, no degeneracy)\n"
    "  --cov-terms FILE per relative pose: the terms of its covariance (t, registered, fused,\n"
    "                   step_m, then censi, map, prior, gain, cov_prev_cur as 36 values\n"
    "                   each, innovation 6), for tools/lidar/calibrate_rel_cov.py\n"
    "  --scan-log FILE  per-scan CSV: status, degeneracy, sigmas, moving-object rejection\n"
    "  --labels DIR     score the moving-object rejection against p3_sim truth labels\n"
    "                   (DIR/NNNNNN.label per scan; never given to the odometry)\n"
    "  --strict         stop at the first unreadable scan (default: skip it, count it, go on)\n"
    "  --set NAME=VALUE a LidarParams number (see --set help), e.g. --set cov_residual_scale=2\n"
    "  --quiet          no per-scan line on stderr\n";

struct Options {
  std::string scans, out, cov, rel, timing, scan_log, labels, cov_terms;
  double rate = 10, t0 = 0;
  bool quiet = false, strict = false;
  p3::lidar::LidarParams params;
};

[[noreturn]] void Usage(const std::string& why) {
  std::cerr << "p3_lidar_odom: " << why << "\n" << kUsage;
  std::exit(2);
}

// LidarParams numbers settable with --set (name as in params.h).
std::map<std::string, double*> Settable(p3::lidar::LidarParams* p) {
  return {{"dynamic.after_weak_max_sigma_m", &p->dynamic.after_weak_max_sigma_m},
          {"dynamic.margin_m", &p->dynamic.margin_m},
          {"dynamic.margin_per_m", &p->dynamic.margin_per_m},
          {"dynamic.max_range_m", &p->dynamic.max_range_m},
          {"dynamic.min_vote_fraction", &p->dynamic.min_vote_fraction},
          {"dynamic.max_extent_m", &p->dynamic.max_extent_m},
          {"dynamic.min_seen_fraction", &p->dynamic.min_seen_fraction},
          {"dynamic.evidence_max_turn_rad", &p->dynamic.evidence_max_turn_rad},
          {"cov_censi_scale", &p->cov_censi_scale},
          {"cov_residual_scale", &p->cov_residual_scale},
          {"cov_step_t_m", &p->cov_step_t_m},
          {"cov_step_t_per_m", &p->cov_step_t_per_m},
          {"cov_step_r_rad", &p->cov_step_r_rad},
          {"cov_step_r_per_m", &p->cov_step_r_per_m},
          {"rel_censi_scale", &p->rel_censi_scale},
          {"rel_residual_scale", &p->rel_residual_scale},
          {"rel_step_t_m", &p->rel_step_t_m},
          {"rel_step_t_per_m", &p->rel_step_t_per_m},
          {"rel_step_r_rad", &p->rel_step_r_rad},
          {"rel_step_r_per_rad", &p->rel_step_r_per_rad},
          {"rel_vertical_factor", &p->rel_vertical_factor},
          {"rel_innovation_scale", &p->rel_innovation_scale},
          {"prior_accel_mps2", &p->prior_accel_mps2},
          {"prior_vert_accel_mps2", &p->prior_vert_accel_mps2},
          {"prior_yaw_accel_radps2", &p->prior_yaw_accel_radps2},
          {"prior_tilt_accel_radps2", &p->prior_tilt_accel_radps2},
          {"degenerate_sigma_m", &p->degenerate_sigma_m},
          {"degenerate_sigma_rad", &p->degenerate_sigma_rad},
          {"prior_gate_chi2", &p->prior_gate_chi2},
          {"max_corr_dist_m", &p->max_corr_dist_m},
          {"odom_max_corr_dist_m", &p->odom_max_corr_dist_m},
          {"huber_delta_m", &p->huber_delta_m},
          {"max_residual_m", &p->max_residual_m},
          {"first_step_search_m", &p->first_step_search_m},
          {"first_step_search_step_m", &p->first_step_search_step_m}};
}
std::map<std::string, int*> SettableInt(p3::lidar::LidarParams* p) {
  return {{"dynamic.lag_short", &p->dynamic.lag_short},
          {"dynamic.lag_long", &p->dynamic.lag_long},
          {"dynamic.min_votes", &p->dynamic.min_votes},
          {"dynamic.azimuth_halo", &p->dynamic.azimuth_halo}};
}

std::map<std::string, bool*> SettableBool(p3::lidar::LidarParams* p) {
  return {{"ground_reject_feet", &p->ground_reject_feet},
          {"dynamic.set_aside_at_start", &p->dynamic.set_aside_at_start},
          {"first_step_free_space", &p->first_step_free_space},
          {"dynamic.require_static_evidence", &p->dynamic.require_static_evidence}};
}

double Number(const std::string& opt, const char* v) {
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (end == v || *end) Usage(opt + " needs a number, got '" + v + "'");
  return x;
}

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> const char* {
      if (i + 1 >= argc) Usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      std::exit(0);
    } else if (a == "-o") {
      o.out = val();
    } else if (a == "--cov") {
      o.cov = val();
    } else if (a == "--rel") {
      o.rel = val();
    } else if (a == "--timing") {
      o.timing = val();
    } else if (a == "--rate") {
      o.rate = Number(a, val());
      if (!(o.rate > 0)) Usage("--rate must be > 0");
    } else if (a == "--t0") {
      o.t0 = Number(a, val());
    } else if (a == "--sensor") {
      const std::string s = val();
      using p3::lidar::SensorModel;
      const std::map<std::string, SensorModel> m = {{"auto", SensorModel::kAuto},
                                                    {"vlp16", SensorModel::kVlp16},
                                                    {"hdl32", SensorModel::kHdl32},
                                                    {"hdl64", SensorModel::kHdl64}};
      if (!m.count(s)) Usage("unknown --sensor " + s);
      o.params.sensor = m.at(s);
    } else if (a == "--cov-method") {
      const std::string s = val();
      if (s != "svd" && s != "hessian") Usage("unknown --cov-method " + s);
      o.params.covariance = s == "svd" ? p3::lidar::CovarianceMethod::kSvdJacobian
                                       : p3::lidar::CovarianceMethod::kHessian;
    } else if (a == "--map-every") {
      const std::string s = val();
      char* end = nullptr;
      const long n = std::strtol(s.c_str(), &end, 10);
      if (*end || n < 1 || n > 100) Usage("--map-every must be an integer in 1..100");
      o.params.map_every_scans = static_cast<int>(n);
    } else if (a == "--no-mapping") {
      o.params.mapping = false;
    } else if (a == "--no-azimuth-time") {
      o.params.azimuth_time = false;
    } else if (a == "--no-drift-model") {
      o.params.drift_model = false;
    } else if (a == "--loop-closure") {
      o.params.loop_closure = true;
    } else if (a == "--no-dynamic") {
      o.params.dynamic.enabled = false;
    } else if (a == "--no-motion-prior") {
      o.params.motion_prior = false;
    } else if (a == "--cov-terms") {
      o.cov_terms = val();
    } else if (a == "--scan-log") {
      o.scan_log = val();
    } else if (a == "--labels") {
      o.labels = val();
    } else if (a == "--strict") {
      o.strict = true;
    } else if (a == "--set") {
      const std::string kv = val();
      const size_t eq = kv.find('=');
      const std::string name = kv.substr(0, eq);
      auto d = Settable(&o.params);
      auto n = SettableInt(&o.params);
      auto b = SettableBool(&o.params);
      if (eq == std::string::npos || (!d.count(name) && !n.count(name) && !b.count(name))) {
        std::string all;
        for (const auto& [k, v] : d) all += " " + k;
        for (const auto& [k, v] : n) all += " " + k;
        for (const auto& [k, v] : b) all += " " + k;
        Usage("--set NAME=VALUE with NAME one of:" + all);
      }
      const double x = Number("--set " + name, kv.c_str() + eq + 1);
      if (d.count(name)) *d[name] = x;
      if (n.count(name)) *n[name] = static_cast<int>(x);
      if (b.count(name)) *b[name] = x != 0;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      Usage("unknown option " + a);
    } else if (o.scans.empty()) {
      o.scans = a;
    } else {
      Usage("more than one SCANS argument");
    }
  }
  if (o.scans.empty() || o.out.empty()) Usage("SCANS and -o are required");
  if (o.cov.empty()) {
    const size_t dot = o.out.rfind('.');
    o.cov = (dot == std::string::npos ? o.out : o.out.substr(0, dot)) + ".cov";
  }
  return o;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void WriteTiming(const std::string& path, const std::map<std::string, std::vector<double>>& st,
                 const std::vector<std::string>& order, double data_time_s) {
  std::ofstream t(path);
  if (!t) throw std::runtime_error(path + ": cannot write");
  t << "module,stage,count,total_ms,median_ms,data_time_s\n";
  for (const std::string& name : order) {
    const auto& v = st.at(name);
    double total = 0;
    for (double x : v) total += x;
    char b[256];
    std::snprintf(b, sizeof(b), "lidar_slam,%s,%zu,%.3f,%.3f,%.3f\n", name.c_str(), v.size(), total,
                  Median(v), data_time_s);
    t << b;
  }
}

std::ofstream OpenOut(const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot write");
  return f;
}

uint64_t Counter(const p3::lidar::LidarOdometry& odom, const std::string& name) {
  for (const auto& [k, v] : odom.Counters())
    if (k == name) return v;
  return 0;
}

// Truth label file of a scan file: DIR/<stem>.label.
std::string LabelPath(const std::string& dir, const std::string& scan_file) {
  std::string stem = scan_file.substr(scan_file.find_last_of('/') + 1);
  stem = stem.substr(0, stem.rfind('.'));
  return dir + "/" + stem + ".label";
}

constexpr uint32_t kMovingCarLabel = 252;  // SemanticKITTI "moving-car" (p3_sim ReturnClass)

struct LabelScore {
  p3::lidar::DetectionScore used;  // over returns that reach the features (or were rejected)
  uint64_t moving_unused = 0;      // moving returns dropped before (not projected, clutter)
  std::map<uint32_t, uint64_t> false_by_class;  // static returns rejected, by truth class
};

// Scores one scan's rejection: positives = returns labelled moving.
void ScoreLabels(const std::vector<uint32_t>& labels, const p3::lidar::OdometryResult& r,
                 LabelScore* total, p3::lidar::DetectionScore* scan) {
  for (size_t i = 0; i < labels.size() && i < r.dynamic_points.size(); ++i) {
    const bool moving = (labels[i] & 0xFFFF) == kMovingCarLabel;
    const uint8_t d = r.dynamic_points[i];
    if (d == p3::lidar::kPointUnused) {
      total->moving_unused += moving;
      continue;
    }
    scan->Add(d == p3::lidar::kPointMoving, moving);
    if (d == p3::lidar::kPointMoving && !moving) total->false_by_class[labels[i] & 0xFFFF]++;
  }
  total->used.Add(*scan);
}

void ScanLogHeader(std::ofstream& f) {
  f << "scan,file,status,degenerate,degenerate_dims,info_ratio_min,innovation_chi2,sigma_x_m,"
       "sigma_y_m,sigma_z_m,sigma_yaw_deg,dynamic_clusters,dynamic_points,label_moving,"
       "label_rejected,label_false,total_ms\n";
}

void ScanLogLine(std::ofstream& f, size_t k, const std::string& file,
                 const p3::lidar::OdometryResult& r, const p3::lidar::DetectionScore& d) {
  const auto& C = r.cov_prev_cur;
  char b[512];
  std::snprintf(b, sizeof b,
                "%zu,%s,%s,%d,%d,%.4g,%.4g,%.5f,%.5f,%.5f,%.5f,%llu,%llu,%llu,%llu,%llu,%.3f\n", k,
                file.c_str(), p3::lidar::ToString(r.status),
                r.status == p3::lidar::ScanStatus::kDegenerate ||
                    r.status == p3::lidar::ScanStatus::kRegistrationFailed,
                r.degenerate_dims, r.info_ratio(0), r.innovation_chi2, std::sqrt(C(0, 0)),
                std::sqrt(C(1, 1)), std::sqrt(C(2, 2)), std::sqrt(C(5, 5)) * 180 / M_PI,
                static_cast<unsigned long long>(r.counters.dynamic_clusters),
                static_cast<unsigned long long>(r.counters.dynamic_points),
                static_cast<unsigned long long>(d.tp + d.fn), static_cast<unsigned long long>(d.tp),
                static_cast<unsigned long long>(d.fp), r.times.total_ms);
  f << b;
}

}  // namespace

int main(int argc, char** argv) {
  p3::lidar::KeepScanBuffersInHeap();
  Options o = Parse(argc, argv);
  if (!o.labels.empty()) o.params.report_dynamic_points = true;
  try {
    const std::vector<std::string> files = p3::lidar::ListScanFiles(o.scans);
    p3::lidar::LidarOdometry odom(o.params);
    std::ofstream tum = OpenOut(o.out), cov = OpenOut(o.cov), rel, relcov, log, terms;
    if (!o.cov_terms.empty()) terms = OpenOut(o.cov_terms);
    if (!o.rel.empty()) {
      rel = OpenOut(o.rel);
      relcov = OpenOut(o.rel + ".cov");
    }
    if (!o.scan_log.empty()) {
      log = OpenOut(o.scan_log);
      ScanLogHeader(log);
    }
    std::map<std::string, std::vector<double>> stages;
    std::vector<std::string> order;
    int written = 0, rejected = 0, loops = 0, unreadable = 0, degenerate = 0;
    LabelScore labels;
    const p3::core::GpsTime t0 = p3::core::GpsTime::FromSeconds(o.t0);
    for (size_t k = 0; k < files.size(); ++k) {
      p3::lidar::LidarScan scan;
      try {
        scan = p3::lidar::ReadScanFile(files[k]);
      } catch (const std::exception& e) {
        // A scan that cannot be read is skipped and counted; the run goes on (--strict stops).
        ++unreadable;
        std::cerr << files[k] << ": unreadable, skipped (" << e.what() << ")\n";
        if (o.strict) throw;
        continue;
      }
      scan.stamp = t0 + double(k) / o.rate;
      scan.scan_period_s = 1.0 / o.rate;
      const p3::lidar::OdometryResult r = odom.Process(scan);
      for (const auto& [name, ms] : r.times.ToList()) {
        if (!stages.count(name)) order.push_back(name);
        stages[name].push_back(ms);
      }
      p3::lidar::DetectionScore scan_score;
      if (!o.labels.empty() && r.pose_valid && !r.dynamic_points.empty()) {
        const auto truth = p3::lidar::ReadLabelFile(LabelPath(o.labels, files[k]));
        if (truth.size() != scan.points.size())
          throw std::runtime_error(LabelPath(o.labels, files[k]) + ": " +
                                   std::to_string(truth.size()) + " labels for " +
                                   std::to_string(scan.points.size()) + " points");
        ScoreLabels(truth, r, &labels, &scan_score);
      }
      if (log.is_open()) ScanLogLine(log, k, files[k], r, scan_score);
      degenerate += r.status == p3::lidar::ScanStatus::kDegenerate;
      if (!o.quiet || !r.pose_valid)
        std::cerr << files[k] << ": " << p3::lidar::ToString(r.status)
                  << (r.message.empty() ? "" : " (" + r.message + ")")
                  << (r.degenerate_dims > 0
                          ? ", " + std::to_string(r.degenerate_dims) + " weak directions"
                          : "")
                  << ", " << r.times.total_ms << " ms\n";
      if (!r.pose_valid) {
        ++rejected;
        continue;
      }
      if (r.loop_closed) ++loops;
      if (!o.quiet && !r.loop_message.empty())
        std::cerr << files[k] << ": " << r.loop_message
                  << (r.loop_closed ? ", pose moved " + std::to_string(r.loop_correction_m) + " m"
                                    : "")
                  << "\n";
      const double ts = r.stamp.Seconds();
      tum << p3::lidar::TumLine(ts, r.T_map_lidar) << "\n";
      cov << p3::lidar::CovLine(ts, r.cov_map_lidar) << "\n";
      if (rel.is_open() && written > 0) {
        rel << p3::lidar::TumLine(ts, r.T_prev_cur) << "\n";
        relcov << p3::lidar::CovLine(ts, r.cov_prev_cur) << "\n";
      }
      if (terms.is_open() && written > 0) {
        const p3::lidar::CovarianceTerms& c = r.cov_terms;
        char b[64];
        std::snprintf(b, sizeof b, "%.6f %d %d %.9g", ts, c.registered ? 1 : 0, c.fused ? 1 : 0,
                      c.step_m);  // the output step (the model uses |t| and its angle)
        terms << b;
        for (const p3::lidar::Matrix6d* m : {&c.censi, &c.map, &c.prior, &c.gain, &r.cov_prev_cur})
          for (int i = 0; i < 36; ++i) {
            std::snprintf(b, sizeof b, " %.9g", (*m)(i / 6, i % 6));
            terms << b;
          }
        for (int i = 0; i < 6; ++i) {
          std::snprintf(b, sizeof b, " %.9g", c.innovation(i));
          terms << b;
        }
        terms << "\n";
      }
      ++written;
    }
    if (!o.timing.empty()) WriteTiming(o.timing, stages, order, files.size() / o.rate);
    std::cerr << "p3_lidar_odom: " << written << " poses, " << rejected << " scans rejected, "
              << unreadable << " unreadable scans skipped, " << degenerate << " degenerate, "
              << Counter(odom, "registrations_rejected_by_prior")
              << " registrations rejected by the motion prior, "
              << (o.params.loop_closure ? std::to_string(loops) + " loops closed (" +
                                              std::to_string(Counter(odom, "loops_rejected")) +
                                              " candidates rejected), "
                                        : "")
              << "median " << Median(stages["total"]) << " ms/scan\n";
    if (!o.labels.empty()) {
      const auto& u = labels.used;
      char b[400];
      std::snprintf(b, sizeof b,
                    "p3_lidar_odom: moving-object rejection vs labels: precision %.4f, recall %.4f "
                    "(%llu moving returns reach the features or were rejected, %llu rejected, "
                    "%llu static returns rejected; %llu moving returns dropped before)\n",
                    u.precision(), u.recall(), static_cast<unsigned long long>(u.tp + u.fn),
                    static_cast<unsigned long long>(u.tp), static_cast<unsigned long long>(u.fp),
                    static_cast<unsigned long long>(labels.moving_unused));
      std::cerr << b << "p3_lidar_odom: static returns rejected by truth class:";
      for (const auto& [cls, n] : labels.false_by_class) std::cerr << " " << cls << ": " << n;
      std::cerr << "\n";
    }
    return written > 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "p3_lidar_odom: " << e.what() << "\n";
    return 1;
  }
}
