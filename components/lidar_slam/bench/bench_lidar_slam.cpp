// bench_lidar_slam: ms per scan and per stage (medians, reported as counters) on the shared real
// scans: six HDL-64E KITTI scans in sequence, the HDL-32 pair and the UrbanNav HDL-32E scan, and
// optionally simulator sweeps (the first 150 scans of $P3_LIDAR_BENCH_SIM_DIR, a p3_sim output
// or a folder of scans: HDL-32E at 10 Hz, 8 m/s, a keyframe about every second scan).
// Single-threaded. Data folder: $P3_SHARED_DATA_DIR or the build-time default.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "p3/lidar/io.h"
#include "p3/lidar/odometry.h"

namespace {

std::string DataDir() {
  const char* e = std::getenv("P3_SHARED_DATA_DIR");
  return std::string(e ? e : P3_SHARED_DATA_DIR) + "/lidar";
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// A copy of s moved by T (a second pose of the sensor for single-scan data).
p3::lidar::LidarScan Moved(const p3::lidar::LidarScan& s, const Eigen::Isometry3d& T) {
  p3::lidar::LidarScan m = s;
  const Eigen::Isometry3f Tf = T.cast<float>();
  for (auto& p : m.points) {
    const Eigen::Vector3f q = Tf * Eigen::Vector3f(p.x, p.y, p.z);
    p.x = q.x();
    p.y = q.y();
    p.z = q.z();
  }
  return m;
}

void Run(benchmark::State& state, const std::vector<p3::lidar::LidarScan>& scans) {
  if (scans.empty()) {
    state.SkipWithError(("no scans under " + DataDir()).c_str());
    return;
  }
  p3::lidar::LidarOdometry odom;
  std::map<std::string, std::vector<double>> st, counts;
  size_t k = 0;
  double t = 0;
  size_t keyframes = 0;
  for (auto _ : state) {
    if (k == scans.size()) {  // restart the sequence on a fresh map
      state.PauseTiming();
      odom.Reset();
      k = 0;
      state.ResumeTiming();
    }
    p3::lidar::LidarScan s = scans[k++];
    s.stamp = p3::core::GpsTime::FromSeconds(t);
    t += 0.1;
    const auto r = odom.Process(s);
    if (r.status == p3::lidar::ScanStatus::kInitialized) continue;  // first scan: no registration
    for (const auto& [name, ms] : r.times.ToList()) st[name].push_back(ms);
    for (const auto& [name, n] : r.counters.ToList())
      if (name.find("features") != std::string::npos ||
          name.find("correspondences") != std::string::npos)
        counts[name].push_back(static_cast<double>(n));
    keyframes += r.is_keyframe;
  }
  for (const auto& [name, v] : st) state.counters[name + "_ms_median"] = Median(v);
  // Keyframe scans also rebuild the map: the mean carries that cost, the median may not.
  double sum = 0;
  for (double ms : st["total"]) sum += ms;
  state.counters["total_ms_mean"] =
      sum / static_cast<double>(std::max<size_t>(1, st["total"].size()));
  for (const auto& [name, v] : counts) state.counters[name + "_median"] = Median(v);
  state.counters["points"] = static_cast<double>(scans[0].points.size());
  state.counters["keyframe_fraction"] =
      static_cast<double>(keyframes) / static_cast<double>(std::max<size_t>(1, st["total"].size()));
}

void BM_Hdl64Seq(benchmark::State& state) {
  std::vector<p3::lidar::LidarScan> scans;
  for (int i = 0; i < 6; ++i) {
    const std::string f = DataDir() + "/hdl64-seq/00000" + std::to_string(i) + ".bin";
    if (std::filesystem::exists(f)) scans.push_back(p3::lidar::ReadKittiBin(f));
  }
  Run(state, scans);
}

void BM_Hdl32Pair(benchmark::State& state) {
  std::vector<p3::lidar::LidarScan> scans;
  for (const char* n : {"fast_gicp_251370668.pcd", "fast_gicp_251371071.pcd"}) {
    const std::string f = DataDir() + "/hdl32-pair/" + n;
    if (std::filesystem::exists(f)) scans.push_back(p3::lidar::ReadPcd(f));
  }
  Run(state, scans);
}

void BM_UrbanNavHdl32(benchmark::State& state) {
  std::vector<p3::lidar::LidarScan> scans;
  const std::string f = DataDir() + "/urbannav-hdl32/scan.pcd";
  if (std::filesystem::exists(f)) {
    const p3::lidar::LidarScan s = p3::lidar::ReadPcd(f);
    // The one scan seen from poses 0.5 m and 1 deg apart along a straight drive.
    for (int i = 0; i < 6; ++i) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(-0.5 * i, 0, 0);
      T.linear() = Eigen::AngleAxisd(-0.0175 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      scans.push_back(Moved(s, T));
    }
  }
  Run(state, scans);
}

void BM_SimSweeps(benchmark::State& state) {
  std::vector<p3::lidar::LidarScan> scans;
  const char* dir = std::getenv("P3_LIDAR_BENCH_SIM_DIR");
  if (!dir) {
    state.SkipWithError("P3_LIDAR_BENCH_SIM_DIR not set (p3_sim output, tools/sim/README.md)");
    return;
  }
  std::string d = dir;
  if (std::filesystem::is_directory(d + "/lidar")) d += "/lidar";
  for (const std::string& f : p3::lidar::ListScanFiles(d)) {
    if (scans.size() == 150) break;
    scans.push_back(p3::lidar::ReadScanFile(f));
  }
  Run(state, scans);
}

}  // namespace

BENCHMARK(BM_Hdl64Seq)->Unit(benchmark::kMillisecond)->Iterations(60);
BENCHMARK(BM_Hdl32Pair)->Unit(benchmark::kMillisecond)->Iterations(60);
BENCHMARK(BM_UrbanNavHdl32)->Unit(benchmark::kMillisecond)->Iterations(60);
BENCHMARK(BM_SimSweeps)->Unit(benchmark::kMillisecond)->Iterations(150);
int main(int argc, char** argv) {
  p3::lidar::KeepScanBuffersInHeap();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
