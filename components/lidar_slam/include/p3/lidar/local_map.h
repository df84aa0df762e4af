// Incremental voxel map of the local keyframe map: per voxel the return nearest the centroid of
// the returns of the live keyframes in it (the same points VoxelDownsample gives on the
// concatenated keyframes), updated per added / dropped keyframe instead of rebuilt.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <vector>

namespace p3::lidar {

class VoxelMap {
 public:
  explicit VoxelMap(double leaf_m = 0.4);
  void Clear();
  // Returns of keyframe `id` (map frame). Ids increase by one per call.
  void Add(uint32_t id, const std::vector<Eigen::Vector3f>& pts);
  // Drops every keyframe with id < first_live; pts = the returns given to Add for them.
  void DropBefore(uint32_t first_live, const std::vector<Eigen::Vector3f>& pts);
  // Representatives, refreshed for the voxels changed since the last call (order unspecified
  // but deterministic: it depends only on the sequence of calls).
  const std::vector<Eigen::Vector3f>& Points();

 private:
  static constexpr uint32_t kNil = 0xFFFFFFFFu;
  static constexpr uint32_t kChunk = 8;  // returns per chunk
  // A voxel's returns (keyframe order, then input order) are a list of chunks of kChunk
  // contiguous returns: its walks read contiguous memory.
  struct Chunk {
    Eigen::Vector3f p[kChunk];
    uint32_t id[kChunk];
    uint32_t next;  // next chunk of the voxel
  };
  struct Voxel {
    uint64_t key;
    Eigen::Vector3f sum;  // float sum of the first `summed` live returns, in order
    uint32_t head, tail;  // chunks, kNil = none
    uint32_t count;       // live returns
    uint32_t summed;
    int32_t out;               // index in out_, -1 = none
    uint8_t head_off, tail_n;  // first return in head, returns in tail
    bool dirty;
  };
  struct Slot {
    uint64_t key;
    uint32_t voxel;  // kNil = empty slot
  };
  struct KeyframeVoxels {  // voxels a keyframe's returns went to, in order (runs merged)
    uint32_t id;
    size_t n_pts;
    std::vector<uint32_t> voxels;
  };
  uint32_t Touch(uint64_t key);
  void MarkDirty(uint32_t v);
  uint32_t FindOrInsert(uint64_t key);
  void Erase(uint64_t key);
  void Rehash(size_t slots);
  void Append(uint32_t v, uint32_t id, const Eigen::Vector3f& p);
  uint32_t NewChunk();
  bool DropFront(Voxel* v);
  void RemoveVoxel(uint32_t vi);
  void Refresh(uint32_t v);

  float inv_leaf_;
  uint32_t first_live_ = 0;
  // Open-addressing hash (linear probing): voxel key -> index in voxels_.
  std::vector<Slot> slots_;
  size_t used_slots_ = 0;
  std::vector<Voxel> voxels_;
  std::vector<uint32_t> free_voxels_;
  std::vector<Chunk> chunks_;
  std::vector<uint32_t> free_chunks_;
  uint64_t last_key_ = 0;  // Touch shortcut: consecutive returns often share a voxel
  uint32_t last_voxel_ = kNil;
  std::deque<KeyframeVoxels> kf_voxels_;  // live keyframes: DropBefore needs no hashing
  std::vector<uint64_t> keys_;            // Add scratch
  std::vector<uint32_t> vox_;             // Add scratch
  std::vector<uint32_t> dirty_;           // voxels, in the order they became dirty
  std::vector<Eigen::Vector3f> out_;
  std::vector<uint32_t> out_voxel_;  // voxel of each out_ entry
};

}  // namespace p3::lidar
