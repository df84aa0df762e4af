// Scan readers (PCD ascii/binary/binary_compressed, KITTI .bin), listing, pose line formats.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "p3/lidar/io.h"

namespace p3::lidar {
namespace {

namespace fs = std::filesystem;

class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("p3_lidar_io_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& bytes) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  static std::string Header(const std::string& fields, const std::string& size,
                            const std::string& type, int n, const std::string& data) {
    return "# .PCD v0.7\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " + type +
           "\nCOUNT " + Counts(fields) + "\nWIDTH " + std::to_string(n) +
           "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA " + data +
           "\n";
  }
  static std::string Counts(const std::string& fields) {
    std::string c;
    for (size_t i = 0, n = 1 + std::count(fields.begin(), fields.end(), ' '); i < n; ++i)
      c += i ? " 1" : "1";
    return c;
  }
  std::string Throws(const std::string& path) {
    try {
      ReadScanFile(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(IoTest, AsciiWithRingAndTime) {
  const std::string p =
      Write("a.pcd", Header("x y z intensity ring time", "4 4 4 4 2 4", "F F F F U F", 2, "ascii") +
                         "1 2 3 4 5 0.01\n-1.5 0 2.25 7 31 0.05\n");
  const LidarScan s = ReadPcd(p);
  ASSERT_EQ(s.points.size(), 2u);
  EXPECT_TRUE(s.has_ring);
  EXPECT_TRUE(s.has_time);
  EXPECT_FLOAT_EQ(s.points[1].x, -1.5f);
  EXPECT_FLOAT_EQ(s.points[1].z, 2.25f);
  EXPECT_EQ(s.points[1].ring, 31);
  EXPECT_FLOAT_EQ(s.points[0].time_s, 0.01f);
}

TEST_F(IoTest, BinaryAndCompressedAgree) {
  // Two points; ring as uint16, Ouster-style time "t" in integer ns.
  struct Rec {
    float x, y, z;
    uint16_t ring;
    uint32_t t;
  } __attribute__((packed));
  const Rec r[2] = {{1, 2, 3, 4, 1000000}, {5, 6, 7, 8, 2000000}};
  std::string bin(reinterpret_cast<const char*>(r), sizeof(r));
  const std::string hdr_fields = "x y z ring t", sizes = "4 4 4 2 4", types = "F F F U U";
  const LidarScan b = ReadPcd(Write("b.pcd", Header(hdr_fields, sizes, types, 2, "binary") + bin));
  ASSERT_EQ(b.points.size(), 2u);
  EXPECT_FLOAT_EQ(b.points[1].y, 6.f);
  EXPECT_EQ(b.points[1].ring, 8);
  EXPECT_NEAR(b.points[1].time_s, 0.002, 1e-9);
  // binary_compressed: field-major columns, LZF literals and a back reference.
  std::string cols;
  for (int f = 0; f < 5; ++f)
    for (int i = 0; i < 2; ++i) {
      const char* base = reinterpret_cast<const char*>(&r[i]);
      const int off[5] = {0, 4, 8, 12, 14}, sz[5] = {4, 4, 4, 2, 4};
      cols.append(base + off[f], sz[f]);
    }
  std::string lzf;
  for (size_t i = 0; i < cols.size(); i += 32) {  // literal runs of <= 32 bytes
    const std::string chunk = cols.substr(i, 32);
    lzf += static_cast<char>(chunk.size() - 1);
    lzf += chunk;
  }
  uint32_t sizes2[2] = {static_cast<uint32_t>(lzf.size()), static_cast<uint32_t>(cols.size())};
  const LidarScan c =
      ReadPcd(Write("c.pcd", Header(hdr_fields, sizes, types, 2, "binary_compressed") +
                                 std::string(reinterpret_cast<const char*>(sizes2), 8) + lzf));
  ASSERT_EQ(c.points.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(c.points[i].x, b.points[i].x);
    EXPECT_EQ(c.points[i].z, b.points[i].z);
    EXPECT_EQ(c.points[i].ring, b.points[i].ring);
  }
  // Back reference: 4 identical x values = 4-byte literal + copy of 12 bytes, 4 back.
  const float one = 1.5f;
  std::string lit(reinterpret_cast<const char*>(&one), 4);
  std::string col_lzf = std::string(1, 3) + lit + std::string(1, char((7 << 5))) +
                        std::string(1, char(12 - 2 - 7)) + std::string(1, char(3));
  std::string all = col_lzf + col_lzf + col_lzf;  // x, y, z columns
  uint32_t s3[2] = {static_cast<uint32_t>(all.size()), 48};
  const LidarScan d =
      ReadPcd(Write("d.pcd", Header("x y z", "4 4 4", "F F F", 4, "binary_compressed") +
                                 std::string(reinterpret_cast<const char*>(s3), 8) + all));
  ASSERT_EQ(d.points.size(), 4u);
  EXPECT_EQ(d.points[3].y, 1.5f);
}

TEST_F(IoTest, ErrorsNameFileAndLine) {
  std::string e = Throws(Write("h.pcd",
                               "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\n"
                               "WIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n"));
  EXPECT_NE(e.find("h.pcd:7: FIELDS, SIZE and TYPE differ"), std::string::npos) << e;
  e = Throws(Write("w.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH abc\n"));
  EXPECT_NE(e.find("w.pcd:5: bad number 'abc'"), std::string::npos) << e;
  e = Throws(Write("r.pcd", Header("x y z", "4 4 4", "F F F", 2, "ascii") + "1 2 3\n1 2\n"));
  EXPECT_NE(e.find("r.pcd:13: expected 3 values"), std::string::npos) << e;
  e = Throws(Write("n.pcd", Header("a b c", "4 4 4", "F F F", 1, "ascii") + "1 2 3\n"));
  EXPECT_NE(e.find("no x, y, z"), std::string::npos) << e;
  e = Throws(Write("k.pcd", Header("x y z", "4 4 4", "F F F", 1, "lzma") + "1 2 3\n"));
  EXPECT_NE(e.find("unknown DATA kind 'lzma'"), std::string::npos) << e;
  // A 1-byte float was read as 4 bytes past the buffer (fuzz_pcd): PCD 0.7 floats are 4 or 8.
  e = Throws(Write("f1.pcd", Header("x y z", "4 4 1", "F F F", 1, "binary") + "\x01"));
  EXPECT_NE(e.find("unsupported field type F1 of z"), std::string::npos) << e;
  e = Throws(Write("ff.pcd", Header("x y z", "4 4 4", "F F FF", 1, "ascii") + "1 2 3\n"));
  EXPECT_NE(e.find("unsupported field type FF4 of z"), std::string::npos) << e;
  e = Throws(Write("bad.bin", std::string(17, '\0')));
  EXPECT_NE(e.find("bad.bin: size 17 is not a multiple of 16"), std::string::npos) << e;
  e = Throws((dir_ / "missing.pcd").string());
  EXPECT_NE(e.find("missing.pcd: cannot open"), std::string::npos) << e;
  e = Throws(Write("x.txt", "1"));
  EXPECT_NE(e.find("unknown scan extension"), std::string::npos) << e;
}

TEST_F(IoTest, TruncatedBinaryKeepsWhatCameBefore) {
  float pts[5] = {1, 2, 3, 4, 5};  // 1 full point of 3 floats + 2 floats
  const std::string p = Write("t.pcd", Header("x y z", "4 4 4", "F F F", 3, "binary") +
                                           std::string(reinterpret_cast<char*>(pts), 20));
  const LidarScan s = ReadPcd(p);
  EXPECT_EQ(s.points.size(), 1u);
}

TEST_F(IoTest, KittiBinAndListing) {
  float v[8] = {1, 2, 3, 0.5f, -4, 5, -6, 0.25f};
  Write("000001.bin", std::string(reinterpret_cast<char*>(v), 32));
  Write("000000.bin", std::string(reinterpret_cast<char*>(v), 16));
  Write("notes.txt", "ignored");
  const auto files = ListScanFiles(dir_.string());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_NE(files[0].find("000000.bin"), std::string::npos);
  const LidarScan s = ReadScanFile(files[1]);
  ASSERT_EQ(s.points.size(), 2u);
  EXPECT_FLOAT_EQ(s.points[1].z, -6.f);
  EXPECT_FALSE(s.has_ring);
  const std::string list = Write("list.txt", "# scans\n000001.bin\n\n000000.bin\n");
  const auto listed = ListScanFiles(list);
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_NE(listed[0].find("000001.bin"), std::string::npos);
  const std::string bad = Write("bad.txt", "000001.bin\nfoo.las\n");
  try {
    ListScanFiles(bad);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:2:"), std::string::npos) << e.what();
  }
}

TEST(PoseLines, TumAndCov) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(1, -2, 0.5);
  EXPECT_EQ(TumLine(1234567890.1234567, T),
            "1234567890.123457 1.000000 -2.000000 0.500000 0.000000000 0.000000000 0.000000000 "
            "1.000000000");
  Matrix6d c = Matrix6d::Identity() * 2;
  const std::string l = CovLine(1.5, c);
  EXPECT_EQ(l.substr(0, 26), "1.500000 2.000000000e+00 0");
  EXPECT_EQ(std::count(l.begin(), l.end(), ' '), 36);
}

TEST(PoseLines, ReadTumPosesRoundTripAndErrors) {
  const std::string path = ::testing::TempDir() + "/p3_read_tum.tum";
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(4, -5, 6);
  {
    std::ofstream f(path);
    f << "# t x y z qx qy qz qw\n\n" << TumLine(10.5, T) << "\n";
  }
  std::vector<double> t;
  const std::vector<Eigen::Isometry3d> poses = ReadTumPoses(path, &t);
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_DOUBLE_EQ(t[0], 10.5);
  EXPECT_LT((poses[0].matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-6);
  {
    std::ofstream f(path, std::ios::app);
    f << "11.0 1 2 3 0 0 0\n";  // one field short
  }
  try {
    ReadTumPoses(path);
    FAIL() << "no error on a malformed line";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("p3_read_tum.tum:4:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadTumPoses(path + ".missing"), std::runtime_error);
}

}  // namespace
}  // namespace p3::lidar
