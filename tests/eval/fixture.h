// Helpers shared by the p3_eval tests: temporary files and synthetic trajectories.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include "p3/eval/trajectory.h"

namespace p3::eval::test {

// The directories of TempDir, removed when the test program ends (kept with P3_KEEP_TEST_FILES).
struct TempDirs {
  std::vector<std::string> dirs;
  ~TempDirs() {
    if (std::getenv("P3_KEEP_TEST_FILES")) return;
    std::error_code ec;
    for (const std::string& d : dirs) std::filesystem::remove_all(d, ec);
  }
};

// A fresh directory under TMPDIR (or /tmp).
inline std::string TempDir(const std::string& tag) {
  static TempDirs made;
  const char* base = std::getenv("TMPDIR");
  std::string tmpl = std::string(base ? base : "/tmp") + "/p3_eval_" + tag + "_XXXXXX";
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  made.dirs.push_back(tmpl);
  return tmpl;
}

inline std::string WriteFile(const std::string& dir, const std::string& name,
                             const std::string& content) {
  const std::string p = dir + "/" + name;
  std::ofstream(p) << content;
  return p;
}

// Truth epochs at 1 Hz from GPS week 2051 tow 46701 in ENU, positions from f(i).
template <typename F>
Trajectory MakeEnu(const std::string& name, size_t n, F f, double t_offset_s = 0) {
  Trajectory t;
  t.name = t.path = name;
  t.format = "synthetic";
  t.frame = PosFrame::kEnu;
  for (size_t i = 0; i < n; ++i) {
    Sample s;
    s.t = core::GpsTime::FromWeekTow(2051, 46701.0 + static_cast<double>(i) + t_offset_s);
    s.pos = f(i);
    t.samples.push_back(s);
  }
  return t;
}

}  // namespace p3::eval::test
