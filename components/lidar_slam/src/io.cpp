// Scan readers (PCD 0.7 ascii/binary/binary_compressed, KITTI .bin) and pose line writers.
#include "p3/lidar/io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace p3::lidar {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void Fail(const std::string& file, int line, const std::string& why) {
  throw std::runtime_error(line > 0 ? file + ":" + std::to_string(line) + ": " + why
                                    : file + ": " + why);
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, 0, "cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Field {
  std::string name;
  int size = 4, count = 1, offset = 0;
  char type = 'F';
};

constexpr size_t kMaxCount = 1 << 16;  // elements per field (PCL's histograms are < 1000)

struct PcdHeader {
  std::vector<Field> fields;
  size_t width = 0, height = 1, points = 0, step = 0, data_pos = 0;
  int data_line = 0;
  std::string data;
};

std::vector<std::string> Tokens(const std::string& s) {
  std::istringstream ss(s);
  std::vector<std::string> t;
  for (std::string w; ss >> w;) t.push_back(w);
  return t;
}

size_t ToSize(const std::string& f, int line, const std::string& v) {
  char* end = nullptr;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (end == v.c_str() || *end != 0 || x < 0) Fail(f, line, "bad number '" + v + "'");
  return static_cast<size_t>(x);
}

PcdHeader ParseHeader(const std::string& f, const std::string& buf) {
  PcdHeader h;
  size_t pos = 0;
  int line = 0;
  std::vector<std::string> sizes, types, counts;
  while (pos < buf.size()) {
    const size_t eol = buf.find('\n', pos);
    if (eol == std::string::npos) Fail(f, line + 1, "header ends before DATA");
    std::string l = buf.substr(pos, eol - pos);
    pos = eol + 1;
    ++line;
    if (!l.empty() && l.back() == '\r') l.pop_back();
    const auto t = Tokens(l);
    if (t.empty() || t[0][0] == '#') continue;
    const std::vector<std::string> v(t.begin() + 1, t.end());
    if (t[0] == "FIELDS") {
      for (const auto& n : v) h.fields.push_back({n});
    } else if (t[0] == "SIZE") {
      sizes = v;
    } else if (t[0] == "TYPE") {
      types = v;
    } else if (t[0] == "COUNT") {
      counts = v;
    } else if (t[0] == "WIDTH" && v.size() == 1) {
      h.width = ToSize(f, line, v[0]);
    } else if (t[0] == "HEIGHT" && v.size() == 1) {
      h.height = ToSize(f, line, v[0]);
    } else if (t[0] == "POINTS" && v.size() == 1) {
      h.points = ToSize(f, line, v[0]);
    } else if (t[0] == "DATA" && v.size() == 1) {
      h.data = v[0];
      h.data_pos = pos;
      h.data_line = line;
      break;
    } else if (t[0] != "VERSION" && t[0] != "VIEWPOINT") {
      Fail(f, line, "unknown header entry '" + t[0] + "'");
    }
  }
  if (h.data.empty()) Fail(f, line, "no DATA line");
  if (h.fields.empty() || sizes.size() != h.fields.size() || types.size() != h.fields.size())
    Fail(f, h.data_line, "FIELDS, SIZE and TYPE differ in length");
  if (!counts.empty() && counts.size() != h.fields.size())
    Fail(f, h.data_line, "COUNT and FIELDS differ in length");
  for (size_t i = 0; i < h.fields.size(); ++i) {
    Field& fd = h.fields[i];
    const size_t size = ToSize(f, h.data_line, sizes[i]);
    fd.type = types[i].size() == 1 ? types[i][0] : '?';
    const size_t count = counts.empty() ? 1 : ToSize(f, h.data_line, counts[i]);
    // PCD 0.7: F is 4 or 8 bytes, I and U 1, 2, 4 or 8.
    if ((fd.type != 'F' && fd.type != 'I' && fd.type != 'U') ||
        !(size == 1 || size == 2 || size == 4 || size == 8) ||
        (fd.type == 'F' && size != 4 && size != 8))
      Fail(f, h.data_line, "unsupported field type " + types[i] + sizes[i] + " of " + fd.name);
    if (count < 1 || count > kMaxCount)
      Fail(f, h.data_line,
           "COUNT " + counts[i] + " of " + fd.name + " outside 1.." + std::to_string(kMaxCount));
    fd.size = static_cast<int>(size);
    fd.count = static_cast<int>(count);
    fd.offset = static_cast<int>(h.step);
    h.step += size * count;
  }
  // Sizes that overflow size_t would make the data checks below meaningless.
  constexpr size_t kMax = std::numeric_limits<size_t>::max();
  if (h.height && h.width > kMax / h.height) Fail(f, h.data_line, "WIDTH x HEIGHT overflows");
  if (h.points == 0) h.points = h.width * h.height;
  if (h.points > kMax / h.step) Fail(f, h.data_line, "POINTS x point size overflows");
  return h;
}

double Value(const uint8_t* p, const Field& f) {
  auto rd = [p](auto v) {
    std::memcpy(&v, p, sizeof(v));
    return static_cast<double>(v);
  };
  if (f.type == 'F') return f.size == 8 ? rd(double()) : rd(float());
  if (f.type == 'I')
    return f.size == 1   ? rd(int8_t())
           : f.size == 2 ? rd(int16_t())
           : f.size == 4 ? rd(int32_t())
                         : rd(int64_t());
  return f.size == 1   ? rd(uint8_t())
         : f.size == 2 ? rd(uint16_t())
         : f.size == 4 ? rd(uint32_t())
                       : rd(uint64_t());
}

// LZF decompression (liblzf format, as used by PCD binary_compressed).
bool Lzf(const uint8_t* in, size_t n_in, uint8_t* out, size_t n_out) {
  size_t i = 0, o = 0;
  while (i < n_in) {
    const unsigned ctrl = in[i++];
    if (ctrl < 32) {  // literal run of ctrl + 1 bytes
      const size_t len = ctrl + 1;
      if (i + len > n_in || o + len > n_out) return false;
      std::memcpy(out + o, in + i, len);
      i += len;
      o += len;
    } else {  // back reference
      size_t len = ctrl >> 5;
      if (len == 7) {
        if (i >= n_in) return false;
        len += in[i++];
      }
      len += 2;
      if (i >= n_in) return false;
      const size_t back = ((ctrl & 0x1f) << 8) + in[i++] + 1;
      if (back > o || o + len > n_out) return false;
      for (size_t k = 0; k < len; ++k, ++o) out[o] = out[o - back];
    }
  }
  return o == n_out;
}

struct FieldMap {
  int x = -1, y = -1, z = -1, intensity = -1, ring = -1, time = -1;
  double time_scale = 1.0;
  bool absolute_time = false;
};

FieldMap MapFields(const std::string& f, const PcdHeader& h) {
  FieldMap m;
  for (size_t i = 0; i < h.fields.size(); ++i) {
    const std::string& n = h.fields[i].name;
    const int k = static_cast<int>(i);
    if (n == "x")
      m.x = k;
    else if (n == "y")
      m.y = k;
    else if (n == "z")
      m.z = k;
    else if (n == "intensity" || n == "i" || n == "reflectance")
      m.intensity = k;
    else if (n == "ring" || n == "laser_id" || n == "line")
      m.ring = k;
    else if (n == "time" || n == "offset_time" || n == "t" || n == "timestamp") {
      m.time = k;
      // Ouster "t" and Livox "offset_time" are integer ns; "timestamp" is absolute seconds.
      if (h.fields[i].type != 'F') m.time_scale = 1e-9;
      m.absolute_time = n == "timestamp";
    }
  }
  if (m.x < 0 || m.y < 0 || m.z < 0) Fail(f, h.data_line, "PCD has no x, y, z fields");
  return m;
}

void Finalize(const FieldMap& m, LidarScan* s) {
  s->has_ring = m.ring >= 0;
  s->has_time = m.time >= 0;
  if (s->has_time && m.absolute_time && !s->points.empty()) {
    float t0 = std::numeric_limits<float>::max();
    for (const auto& p : s->points) t0 = std::min(t0, p.time_s);
    for (auto& p : s->points) p.time_s -= t0;
  }
}

}  // namespace

LidarScan ReadPcd(const std::string& path) {
  const std::string buf = ReadAll(path);
  const PcdHeader h = ParseHeader(path, buf);
  const FieldMap m = MapFields(path, h);
  LidarScan s;
  // Every point takes at least one byte of the file: POINTS cannot make us allocate more.
  s.points.reserve(std::min(h.points, buf.size()));
  auto make = [&](auto get) {
    PointXYZIRT q;
    q.x = static_cast<float>(get(m.x));
    q.y = static_cast<float>(get(m.y));
    q.z = static_cast<float>(get(m.z));
    if (m.intensity >= 0) q.intensity = static_cast<float>(get(m.intensity));
    if (m.ring >= 0) {
      const double r = get(m.ring);
      if (!(r >= -1 && r <= std::numeric_limits<int32_t>::max()))
        Fail(path, 0,
             "point " + std::to_string(s.points.size()) + ": ring " + std::to_string(r) +
                 " is not a beam index");
      q.ring = static_cast<int32_t>(r);
    }
    if (m.time >= 0) q.time_s = static_cast<float>(get(m.time) * m.time_scale);
    return q;
  };
  if (h.data == "ascii") {
    std::istringstream in(buf.substr(h.data_pos));
    std::string line;
    int ln = h.data_line;
    std::vector<double> v;
    while (s.points.size() < h.points && std::getline(in, line)) {
      ++ln;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      std::istringstream ls(line);
      v.clear();
      for (const Field& f : h.fields)
        for (int c = 0; c < f.count; ++c) {
          std::string tok;
          if (!(ls >> tok))
            Fail(path, ln, "expected " + std::to_string(h.fields.size()) + " values");
          char* end = nullptr;
          const double x = std::strtod(tok.c_str(), &end);
          if (end == tok.c_str() || *end != 0) Fail(path, ln, "bad number '" + tok + "'");
          if (c == 0) v.push_back(x);
        }
      s.points.push_back(make([&](int k) { return v[k]; }));
    }
  } else if (h.data == "binary" || h.data == "binary_compressed") {
    std::vector<uint8_t> raw;
    const uint8_t* base = reinterpret_cast<const uint8_t*>(buf.data()) + h.data_pos;
    size_t avail = buf.size() - h.data_pos, n = h.points;
    bool columns = false;
    if (h.data == "binary_compressed") {
      uint32_t csize = 0, usize = 0;
      if (avail < 8) Fail(path, h.data_line, "truncated compressed block header");
      std::memcpy(&csize, base, 4);
      std::memcpy(&usize, base + 4, 4);
      if (csize > avail - 8 || usize != h.points * h.step)
        Fail(path, h.data_line, "compressed sizes do not match the header");
      raw.resize(usize);
      if (!Lzf(base + 8, csize, raw.data(), usize)) Fail(path, h.data_line, "corrupt LZF data");
      base = raw.data();
      avail = usize;
      columns = true;  // field-major layout
    }
    if (avail < n * h.step) {
      n = avail / h.step;
      std::cerr << "warning: " << path << ": truncated, " << n << " of " << h.points
                << " points read\n";
    }
    for (size_t i = 0; i < n; ++i)
      s.points.push_back(make([&](int k) {
        const Field& f = h.fields[k];
        const size_t off =
            columns ? f.offset * h.points + i * f.size * f.count : i * h.step + f.offset;
        return Value(base + off, f);
      }));
  } else {
    Fail(path, h.data_line, "unknown DATA kind '" + h.data + "'");
  }
  if (h.data == "ascii" && s.points.size() < h.points)
    std::cerr << "warning: " << path << ": truncated, " << s.points.size() << " of " << h.points
              << " points read\n";
  Finalize(m, &s);
  // An organised cloud of 16/32/64/128 rows without a ring field: one row per ring.
  const size_t H = h.height;
  if (!s.has_ring && (H == 16 || H == 32 || H == 64 || H == 128) &&
      s.points.size() == h.width * H) {
    for (size_t i = 0; i < s.points.size(); ++i)
      s.points[i].ring = static_cast<int32_t>(i / h.width);
    s.has_ring = true;
    s.ring_count = static_cast<int>(H);
  }
  return s;
}

LidarScan ReadKittiBin(const std::string& path) {
  const std::string buf = ReadAll(path);
  if (buf.size() % 16 != 0)
    Fail(path, 0,
         "size " + std::to_string(buf.size()) +
             " is not a multiple of 16 (float32 x, y, z, reflectance)");
  LidarScan s;
  const size_t n = buf.size() / 16;
  s.points.resize(n);
  for (size_t i = 0; i < n; ++i) {
    float v[4];
    std::memcpy(v, buf.data() + 16 * i, 16);
    s.points[i].x = v[0];
    s.points[i].y = v[1];
    s.points[i].z = v[2];
    s.points[i].intensity = v[3];
  }
  return s;
}

LidarScan ReadScanFile(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".pcd") return ReadPcd(path);
  if (ext == ".bin") return ReadKittiBin(path);
  Fail(path, 0, "unknown scan extension '" + ext + "' (expected .pcd or .bin)");
}

std::vector<std::string> ListScanFiles(const std::string& arg) {
  std::vector<std::string> out;
  std::error_code ec;
  auto is_scan = [](const fs::path& p) {
    return p.extension() == ".pcd" || p.extension() == ".bin";
  };
  if (fs::is_directory(arg, ec)) {
    for (const auto& e : fs::directory_iterator(arg, ec))
      if (e.is_regular_file() && is_scan(e.path())) out.push_back(e.path().string());
    std::sort(out.begin(), out.end());
    if (out.empty()) Fail(arg, 0, "folder holds no .pcd or .bin scan");
    return out;
  }
  if (!fs::exists(arg, ec)) Fail(arg, 0, "no such file or folder");
  if (is_scan(arg)) return {arg};
  std::ifstream in(arg);
  if (!in) Fail(arg, 0, "cannot open");
  const fs::path dir = fs::path(arg).parent_path();
  std::string line;
  for (int ln = 1; std::getline(in, line); ++ln) {
    const auto t = Tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    fs::path p(t[0]);
    if (p.is_relative()) p = dir / p;
    if (!is_scan(p)) Fail(arg, ln, "not a .pcd or .bin path: " + t[0]);
    out.push_back(p.string());
  }
  if (out.empty()) Fail(arg, 0, "list holds no scan");
  return out;
}

std::string TumLine(double t_s, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d p = T.translation();
  char b[256];
  std::snprintf(b, sizeof(b), "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f", t_s, p.x(), p.y(), p.z(),
                q.x(), q.y(), q.z(), q.w());
  return b;
}

std::vector<Eigen::Isometry3d> ReadTumPoses(const std::string& path,
                                            std::vector<double>* stamps_s) {
  std::ifstream f(path);
  if (!f) Fail(path, 0, "cannot open");
  std::vector<Eigen::Isometry3d> out;
  if (stamps_s) stamps_s->clear();
  std::string line;
  for (int n = 1; std::getline(f, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    std::istringstream s(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(s >> t >> x >> y >> z >> qx >> qy >> qz >> qw))
      Fail(path, n, "expected 't x y z qx qy qz qw'");
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    if (!(std::fabs(q.norm() - 1.0) < 1e-3)) Fail(path, n, "quaternion not of unit norm");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, z);
    out.push_back(T);
    if (stamps_s) stamps_s->push_back(t);
  }
  return out;
}

std::string CovLine(double t_s, const Matrix6d& cov) {
  std::string s;
  char b[64];
  std::snprintf(b, sizeof(b), "%.6f", t_s);
  s = b;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      std::snprintf(b, sizeof(b), " %.9e", cov(i, j));
      s += b;
    }
  return s;
}

std::vector<Matrix6d> ReadCovFile(const std::string& path, std::vector<double>* stamps_s) {
  std::ifstream f(path);
  if (!f) Fail(path, 0, "cannot open");
  std::vector<Matrix6d> out;
  if (stamps_s) stamps_s->clear();
  std::string line;
  for (int n = 1; std::getline(f, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    std::istringstream s(line);
    double t;
    Matrix6d C;
    if (!(s >> t)) Fail(path, n, "expected 't c00 ... c55'");
    for (int i = 0; i < 36; ++i)
      if (!(s >> C(i / 6, i % 6))) Fail(path, n, "expected 36 covariance values");
    out.push_back(C);
    if (stamps_s) stamps_s->push_back(t);
  }
  return out;
}

std::vector<uint32_t> ReadLabelFile(const std::string& path) {
  const std::string buf = ReadAll(path);
  if (buf.size() % 4 != 0)
    Fail(path, 0, "size " + std::to_string(buf.size()) + " is not a multiple of 4 (uint32 labels)");
  std::vector<uint32_t> out(buf.size() / 4);
  if (!out.empty()) std::memcpy(out.data(), buf.data(), buf.size());
  return out;
}

}  // namespace p3::lidar
