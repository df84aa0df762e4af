// lidar_front_dump: runs the front end (project, ground, segment, features, deskew) on scan
// files and writes, per scan, the counters and every feature point with its time as exact hex
// floats (%a), so two builds can be compared byte for byte; prints per-stage CPU-time medians.
// Usage: lidar_front_dump OUT.txt [--every N] [--repeat K] SCANS...  (SCANS as ListScanFiles)

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "p3/core/time.h"
#include "p3/lidar/io.h"
#include "p3/lidar/odometry.h"
#include "p3/lidar/preprocess.h"

namespace {

using namespace p3::lidar;

void DumpSet(FILE* f, const char* name, const PointVec& p, const std::vector<float>& t) {
  std::fprintf(f, "%s %zu %zu\n", name, p.size(), t.size());
  for (size_t i = 0; i < p.size(); ++i)
    std::fprintf(f, "%a %a %a %a\n", p[i].x(), p[i].y(), p[i].z(), i < t.size() ? t[i] : 0.f);
}

void DumpFeatures(FILE* f, const char* tag, const FeatureSet& s) {
  std::fprintf(f, "[%s]\n", tag);
  DumpSet(f, "sharp", s.sharp, s.sharp_t);
  DumpSet(f, "less_sharp", s.less_sharp, s.less_sharp_t);
  DumpSet(f, "flat", s.flat, s.flat_t);
  DumpSet(f, "less_flat", s.less_flat, s.less_flat_t);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s OUT.txt [--every N] [--repeat K] SCANS...\n", argv[0]);
    return 2;
  }
  KeepScanBuffersInHeap();
  FILE* out = std::fopen(argv[1], "w");
  if (!out) {
    std::fprintf(stderr, "cannot write %s\n", argv[1]);
    return 1;
  }
  int every = 1, repeat = 1;
  std::vector<std::string> files;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--every") && i + 1 < argc) {
      every = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else {
      for (const std::string& f : ListScanFiles(argv[i])) files.push_back(f);
    }
  }
  std::vector<LidarScan> scans;
  for (size_t i = 0; i < files.size(); i += every) scans.push_back(ReadScanFile(files[i]));
  // A fixed motion for the deskew stage: 0.8 m forward, 2 deg yaw over 0.1 s.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.8, 0.05, 0.01);
  T.linear() = Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const LidarParams p;
  std::map<std::string, std::vector<double>> ms;
  std::map<std::string, int> methods;  // ring assignment used
  for (int rep = 0; rep < repeat; ++rep) {
    for (size_t i = 0; i < scans.size(); ++i) {
      ScanCounters c;
      double t0 = p3::core::ThreadCpuMs();
      const RangeImage img = ProjectScan(scans[i], p, &c);
      double t1 = p3::core::ThreadCpuMs();
      std::vector<int32_t> labels = SegmentGround(img, p, &c);
      double t2 = p3::core::ThreadCpuMs();
      SegmentClusters(img, p, &labels, &c);
      double t3 = p3::core::ThreadCpuMs();
      const FeatureSet raw = ExtractFeatures(img, labels, p, &c);
      double t4 = p3::core::ThreadCpuMs();
      const FeatureSet fd = DeskewFeatures(raw, T, 0.1);
      double t5 = p3::core::ThreadCpuMs();
      ms["project"].push_back(t1 - t0);
      ms["ground"].push_back(t2 - t1);
      ms["segment"].push_back(t3 - t2);
      ms["features"].push_back(t4 - t3);
      ms["deskew"].push_back(t5 - t4);
      ms["front"].push_back(t5 - t0);
      if (rep > 0) continue;
      methods[AssignRings(scans[i], p).method]++;
      std::fprintf(out, "=== %s rows %d cols %d\n", files[i * every].c_str(), img.rows, img.cols);
      for (const auto& [name, v] : c.ToList())
        std::fprintf(out, "%s %llu\n", name.c_str(), static_cast<unsigned long long>(v));
      DumpFeatures(out, "raw", raw);
      DumpFeatures(out, "deskewed", fd);
    }
  }
  std::fclose(out);
  std::printf("%zu scans x %d:", scans.size(), repeat);
  for (const char* s : {"project", "ground", "segment", "features", "deskew", "front"})
    std::printf(" %s %.3f", s, Median(ms[s]));
  std::printf(" ms (medians); rings:");
  for (const auto& [m, n] : methods) std::printf(" %s x%d", m.c_str(), n);
  std::printf("\n");
  return 0;
}
