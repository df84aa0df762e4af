// p3_lidar_odom [options] SCANS -o TRAJ.tum : LiDAR-only odometry and mapping over scan files.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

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
    "  --quiet          no per-scan line on stderr\n";

struct Options {
  std::string scans, out, cov, rel, timing;
  double rate = 10, t0 = 0;
  bool quiet = false;
  p3::lidar::LidarParams params;
};

[[noreturn]] void Usage(const std::string& why) {
  std::cerr << "p3_lidar_odom: " << why << "\n" << kUsage;
  std::exit(2);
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

}  // namespace

int main(int argc, char** argv) {
  p3::lidar::KeepScanBuffersInHeap();
  const Options o = Parse(argc, argv);
  try {
    const std::vector<std::string> files = p3::lidar::ListScanFiles(o.scans);
    p3::lidar::LidarOdometry odom(o.params);
    std::ofstream tum = OpenOut(o.out), cov = OpenOut(o.cov), rel, relcov;
    if (!o.rel.empty()) {
      rel = OpenOut(o.rel);
      relcov = OpenOut(o.rel + ".cov");
    }
    std::map<std::string, std::vector<double>> stages;
    std::vector<std::string> order;
    int written = 0, rejected = 0, loops = 0;
    const p3::core::GpsTime t0 = p3::core::GpsTime::FromSeconds(o.t0);
    for (size_t k = 0; k < files.size(); ++k) {
      p3::lidar::LidarScan scan = p3::lidar::ReadScanFile(files[k]);
      scan.stamp = t0 + double(k) / o.rate;
      scan.scan_period_s = 1.0 / o.rate;
      const p3::lidar::OdometryResult r = odom.Process(scan);
      for (const auto& [name, ms] : r.times.ToList()) {
        if (!stages.count(name)) order.push_back(name);
        stages[name].push_back(ms);
      }
      if (!o.quiet || !r.pose_valid)
        std::cerr << files[k] << ": " << p3::lidar::ToString(r.status)
                  << (r.message.empty() ? "" : " (" + r.message + ")") << ", " << r.times.total_ms
                  << " ms\n";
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
      ++written;
    }
    if (!o.timing.empty()) WriteTiming(o.timing, stages, order, files.size() / o.rate);
    std::cerr << "p3_lidar_odom: " << written << " poses, " << rejected << " scans rejected, "
              << (o.params.loop_closure ? std::to_string(loops) + " loops closed (" +
                                              std::to_string(Counter(odom, "loops_rejected")) +
                                              " candidates rejected), "
                                        : "")
              << "median " << Median(stages["total"]) << " ms/scan\n";
    return written > 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "p3_lidar_odom: " << e.what() << "\n";
    return 1;
  }
}
