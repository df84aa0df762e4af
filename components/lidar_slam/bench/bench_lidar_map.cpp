// bench_lidar_map: CPU ms of the local-map keyframe update (VoxelMap add / drop / refresh and the
// two map KD-trees) and of the per-scan KD-tree of the previous scan's features, on the features
// and odometry poses of the first 150 sweeps of $P3_LIDAR_BENCH_SIM_DIR (p3_sim output).
// Medians per keyframe / per scan are reported as counters. Single-threaded.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <deque>
#include <filesystem>

#include "p3/core/time.h"
#include "p3/lidar/io.h"
#include "p3/lidar/kdtree.h"
#include "p3/lidar/local_map.h"
#include "p3/lidar/odometry.h"
#include "p3/lidar/preprocess.h"

namespace {

using namespace p3::lidar;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Frame {
  Eigen::Isometry3d T_map_lidar;
  bool keyframe;
  PointVec edges, surfs;  // less sharp / less flat, deskewed, lidar frame
};

// Features and odometry poses of the sweeps (computed once).
const std::vector<Frame>& Frames() {
  static std::vector<Frame> frames;
  static bool done = false;
  if (done) return frames;
  done = true;
  const char* dir = std::getenv("P3_LIDAR_BENCH_SIM_DIR");
  if (!dir) return frames;
  std::string d = dir;
  if (std::filesystem::is_directory(d + "/lidar")) d += "/lidar";
  LidarOdometry odom;
  const LidarParams& p = odom.params();
  double t = 0;
  for (const std::string& f : ListScanFiles(d)) {
    if (frames.size() == 150) break;
    LidarScan s = ReadScanFile(f);
    s.stamp = p3::core::GpsTime::FromSeconds(t += 0.1);
    const OdometryResult r = odom.Process(s);
    ScanCounters c;
    const RangeImage img = ProjectScan(s, p, &c);
    std::vector<int32_t> labels = SegmentGround(img, p, &c);
    SegmentClusters(img, p, &labels, &c);
    const FeatureSet fs = DeskewFeatures(ExtractFeatures(img, labels, p, &c), r.T_prev_cur, 0.1);
    frames.push_back({r.T_map_lidar, r.is_keyframe, fs.less_sharp, fs.less_flat});
  }
  return frames;
}

// LidarOdometry's keyframe update: transform, add, drop the oldest, refresh, trees.
void BM_KeyframeUpdate(benchmark::State& state) {
  const std::vector<Frame>& frames = Frames();
  if (frames.empty()) {
    state.SkipWithError("P3_LIDAR_BENCH_SIM_DIR not set or empty (p3_sim output)");
    return;
  }
  const LidarParams p;
  std::vector<double> xform, add, drop, points, build, total;
  for (auto _ : state) {
    VoxelMap ev(p.map_edge_voxel_m), sv(p.map_surf_voxel_m);
    KdTree3f te, ts;
    struct Kf {
      PointVec e, s;
      uint32_t id;
    };
    std::deque<Kf> kfs;
    uint32_t next = 0;
    for (const Frame& f : frames) {
      if (!f.keyframe && next > 0) continue;
      const double t0 = p3::core::ThreadCpuMs();
      kfs.push_back({TransformedPoints(f.edges, f.T_map_lidar),
                     TransformedPoints(f.surfs, f.T_map_lidar), next++});
      const double ta = p3::core::ThreadCpuMs();
      ev.Add(kfs.back().id, kfs.back().e);
      sv.Add(kfs.back().id, kfs.back().s);
      const double t1 = p3::core::ThreadCpuMs();
      while (static_cast<int>(kfs.size()) > p.map_keyframes) {
        ev.DropBefore(kfs.front().id + 1, kfs.front().e);
        sv.DropBefore(kfs.front().id + 1, kfs.front().s);
        kfs.pop_front();
      }
      const double t2 = p3::core::ThreadCpuMs();
      const PointVec me = ev.Points(), ms = sv.Points();
      const double t3 = p3::core::ThreadCpuMs();
      te.Build(me);
      ts.Build(ms);
      const double t4 = p3::core::ThreadCpuMs();
      benchmark::DoNotOptimize(te.size() + ts.size());
      xform.push_back(ta - t0);
      add.push_back(t1 - ta);
      drop.push_back(t2 - t1);
      points.push_back(t3 - t2);
      build.push_back(t4 - t3);
      total.push_back(t4 - t0);
    }
  }
  state.counters["transform_ms_median"] = Median(xform);
  state.counters["add_ms_median"] = Median(add);
  state.counters["drop_ms_median"] = Median(drop);
  state.counters["points_ms_median"] = Median(points);
  state.counters["build_ms_median"] = Median(build);
  state.counters["keyframe_ms_median"] = Median(total);
}

// The per-scan tree pair of the previous scan's features.
void BM_ScanTreeBuild(benchmark::State& state) {
  const std::vector<Frame>& frames = Frames();
  if (frames.empty()) {
    state.SkipWithError("P3_LIDAR_BENCH_SIM_DIR not set or empty (p3_sim output)");
    return;
  }
  KdTree3f te, ts;
  std::vector<double> ms;
  size_t k = 0;
  for (auto _ : state) {
    const Frame& f = frames[k++ % frames.size()];
    const double t0 = p3::core::ThreadCpuMs();
    te.Build(f.edges);
    ts.Build(f.surfs);
    ms.push_back(p3::core::ThreadCpuMs() - t0);
    benchmark::DoNotOptimize(te.size() + ts.size());
  }
  state.counters["scan_build_ms_median"] = Median(ms);
}

}  // namespace

BENCHMARK(BM_KeyframeUpdate)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ScanTreeBuild)->Unit(benchmark::kMillisecond)->Iterations(600);
int main(int argc, char** argv) {
  KeepScanBuffersInHeap();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
