// Incremental voxel map (see local_map.h): the representative of a voxel is recomputed only when
// a keyframe adds or drops returns in it. The returns live in one pool (per-voxel linked lists,
// freed entries reused) and the voxels in an open-addressing hash: no allocation per voxel.
#include "p3/lidar/local_map.h"

#include <algorithm>
#include <limits>

#include "p3/lidar/preprocess.h"

namespace p3::lidar {
namespace {

size_t Home(uint64_t key, size_t mask) {
  return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & mask;
}

}  // namespace

VoxelMap::VoxelMap(double leaf_m) : inv_leaf_(static_cast<float>(1.0 / leaf_m)) {}

void VoxelMap::Clear() {
  std::fill(slot_voxel_.begin(), slot_voxel_.end(), kNil);
  used_slots_ = 0;
  voxels_.clear();
  free_voxels_.clear();
  entries_.clear();
  free_entry_ = kNil;
  last_voxel_ = kNil;
  dirty_.clear();
  out_.clear();
  out_voxel_.clear();
  first_live_ = 0;
}

void VoxelMap::Rehash(size_t slots) {
  std::vector<uint64_t> keys(slots);
  std::vector<uint32_t> vox(slots, kNil);
  const size_t mask = slots - 1;
  for (size_t s = 0; s < slot_voxel_.size(); ++s) {
    if (slot_voxel_[s] == kNil) continue;
    size_t i = Home(slot_key_[s], mask);
    while (vox[i] != kNil) i = (i + 1) & mask;
    keys[i] = slot_key_[s];
    vox[i] = slot_voxel_[s];
  }
  slot_key_.swap(keys);
  slot_voxel_.swap(vox);
}

uint32_t VoxelMap::FindOrInsert(uint64_t key) {
  if (2 * (used_slots_ + 1) > slot_voxel_.size())
    Rehash(std::max<size_t>(1024, 2 * slot_voxel_.size()));
  const size_t mask = slot_voxel_.size() - 1;
  size_t i = Home(key, mask);
  for (; slot_voxel_[i] != kNil; i = (i + 1) & mask)
    if (slot_key_[i] == key) return slot_voxel_[i];
  uint32_t v;
  if (!free_voxels_.empty()) {
    v = free_voxels_.back();
    free_voxels_.pop_back();
  } else {
    v = static_cast<uint32_t>(voxels_.size());
    voxels_.emplace_back();
  }
  voxels_[v] = {key, kNil, kNil, 0, -1, false};
  slot_key_[i] = key;
  slot_voxel_[i] = v;
  ++used_slots_;
  return v;
}

// Linear-probing deletion by backward shift (no tombstones).
void VoxelMap::Erase(uint64_t key) {
  const size_t mask = slot_voxel_.size() - 1;
  size_t i = Home(key, mask);
  while (slot_key_[i] != key || slot_voxel_[i] == kNil) i = (i + 1) & mask;
  for (size_t j = (i + 1) & mask; slot_voxel_[j] != kNil; j = (j + 1) & mask) {
    const size_t h = Home(slot_key_[j], mask);
    // Entry j may move to the hole at i unless its home lies cyclically in (i, j].
    const bool home_between = i <= j ? (i < h && h <= j) : (i < h || h <= j);
    if (home_between) continue;
    slot_key_[i] = slot_key_[j];
    slot_voxel_[i] = slot_voxel_[j];
    i = j;
  }
  slot_voxel_[i] = kNil;
  --used_slots_;
}

uint32_t VoxelMap::Touch(const Eigen::Vector3f& p) {
  const uint64_t key = VoxelKey(p, inv_leaf_);
  const uint32_t v = (last_voxel_ != kNil && key == last_key_) ? last_voxel_ : FindOrInsert(key);
  last_key_ = key;
  last_voxel_ = v;
  if (!voxels_[v].dirty) {
    voxels_[v].dirty = true;
    dirty_.push_back(v);
  }
  return v;
}

void VoxelMap::Add(uint32_t id, const std::vector<Eigen::Vector3f>& pts) {
  if (slot_voxel_.empty()) {
    size_t n = 1024;
    while (n < 8 * pts.size()) n *= 2;
    Rehash(n);
  }
  for (const Eigen::Vector3f& p : pts) {
    const uint32_t v = Touch(p);
    uint32_t e = free_entry_;
    if (e != kNil) {
      free_entry_ = entries_[e].next;
      entries_[e] = {p, id, kNil};
    } else {
      e = static_cast<uint32_t>(entries_.size());
      entries_.push_back({p, id, kNil});
    }
    Voxel& x = voxels_[v];
    if (x.tail == kNil)
      x.head = e;
    else
      entries_[x.tail].next = e;
    x.tail = e;
    ++x.count;
  }
}

void VoxelMap::DropBefore(uint32_t first_live, const std::vector<Eigen::Vector3f>& pts) {
  first_live_ = std::max(first_live_, first_live);
  for (const Eigen::Vector3f& p : pts) Touch(p);
}

// Same arithmetic as VoxelDownsampleIndices: float centroid summed in input order, first
// nearest return on ties.
void VoxelMap::Refresh(uint32_t vi) {
  Voxel& v = voxels_[vi];
  v.dirty = false;
  while (v.head != kNil && entries_[v.head].id < first_live_) {  // oldest keyframes first
    const uint32_t e = v.head;
    v.head = entries_[e].next;
    entries_[e].next = free_entry_;
    free_entry_ = e;
    --v.count;
  }
  if (v.head == kNil) {
    if (v.out >= 0) {  // swap-remove the representative
      const int32_t i = v.out;
      out_[i] = out_.back();
      out_voxel_[i] = out_voxel_.back();
      out_.pop_back();
      out_voxel_.pop_back();
      if (i < static_cast<int32_t>(out_.size())) voxels_[out_voxel_[i]].out = i;
    }
    Erase(v.key);
    free_voxels_.push_back(vi);
    if (last_voxel_ == vi) last_voxel_ = kNil;
    return;
  }
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (uint32_t e = v.head; e != kNil; e = entries_[e].next) c += entries_[e].p;
  c /= static_cast<float>(v.count);
  float best = std::numeric_limits<float>::max();
  uint32_t bi = v.head;
  for (uint32_t e = v.head; e != kNil; e = entries_[e].next) {
    const float d2 = (entries_[e].p - c).squaredNorm();
    if (d2 < best) best = d2, bi = e;
  }
  if (v.out < 0) {
    v.out = static_cast<int32_t>(out_.size());
    out_.push_back(entries_[bi].p);
    out_voxel_.push_back(vi);
  } else {
    out_[v.out] = entries_[bi].p;
  }
}

const std::vector<Eigen::Vector3f>& VoxelMap::Points() {
  for (uint32_t v : dirty_)
    if (voxels_[v].dirty) Refresh(v);
  dirty_.clear();
  return out_;
}

}  // namespace p3::lidar
