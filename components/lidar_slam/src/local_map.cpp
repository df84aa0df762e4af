// Incremental voxel map (see local_map.h): the representative of a voxel is recomputed only when
// a keyframe adds or drops returns in it. The returns live in one pool of fixed-size chunks (a
// list of chunks per voxel, freed chunks reused) and the voxels in an open-addressing hash: no
// allocation per voxel. A voxel that only gained returns since its last refresh extends its
// float sum (the same additions in the same order as a full re-sum).
#include "p3/lidar/local_map.h"

#include <algorithm>
#include <limits>

#include "p3/lidar/preprocess.h"

namespace p3::lidar {
namespace {

// Fibonacci hashing: the top bits of the product depend on every bit of the key (the low ones
// do not see x, bits 42-62: whole rows of voxels along x would share a home slot).
size_t Home(uint64_t key, size_t mask) {
  return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> (64 - __builtin_ctzll(mask + 1)));
}

}  // namespace

VoxelMap::VoxelMap(double leaf_m) : inv_leaf_(static_cast<float>(1.0 / leaf_m)) {}

void VoxelMap::Clear() {
  for (Slot& s : slots_) s.voxel = kNil;
  used_slots_ = 0;
  voxels_.clear();
  free_voxels_.clear();
  chunks_.clear();
  free_chunks_.clear();
  last_voxel_ = kNil;
  kf_voxels_.clear();
  dirty_.clear();
  out_.clear();
  out_voxel_.clear();
  first_live_ = 0;
}

void VoxelMap::Rehash(size_t slots) {
  std::vector<Slot> fresh(slots, Slot{0, kNil});
  const size_t mask = slots - 1;
  for (const Slot& s : slots_) {
    if (s.voxel == kNil) continue;
    size_t i = Home(s.key, mask);
    while (fresh[i].voxel != kNil) i = (i + 1) & mask;
    fresh[i] = s;
  }
  slots_.swap(fresh);
}

uint32_t VoxelMap::FindOrInsert(uint64_t key) {
  if (2 * (used_slots_ + 1) > slots_.size()) Rehash(std::max<size_t>(1024, 2 * slots_.size()));
  const size_t mask = slots_.size() - 1;
  size_t i = Home(key, mask);
  for (; slots_[i].voxel != kNil; i = (i + 1) & mask)
    if (slots_[i].key == key) return slots_[i].voxel;
  uint32_t v;
  if (!free_voxels_.empty()) {
    v = free_voxels_.back();
    free_voxels_.pop_back();
  } else {
    v = static_cast<uint32_t>(voxels_.size());
    voxels_.emplace_back();
  }
  voxels_[v] = {key, Eigen::Vector3f::Zero(), kNil, kNil, 0, 0, -1, 0, 0, false};
  slots_[i] = {key, v};
  ++used_slots_;
  return v;
}

// Linear-probing deletion by backward shift (no tombstones).
void VoxelMap::Erase(uint64_t key) {
  const size_t mask = slots_.size() - 1;
  size_t i = Home(key, mask);
  while (slots_[i].key != key || slots_[i].voxel == kNil) i = (i + 1) & mask;
  for (size_t j = (i + 1) & mask; slots_[j].voxel != kNil; j = (j + 1) & mask) {
    const size_t h = Home(slots_[j].key, mask);
    // Entry j may move to the hole at i unless its home lies cyclically in (i, j].
    const bool home_between = i <= j ? (i < h && h <= j) : (i < h || h <= j);
    if (home_between) continue;
    slots_[i] = slots_[j];
    i = j;
  }
  slots_[i].voxel = kNil;
  --used_slots_;
}

void VoxelMap::MarkDirty(uint32_t v) {
  if (!voxels_[v].dirty) {
    voxels_[v].dirty = true;
    dirty_.push_back(v);
  }
}

uint32_t VoxelMap::Touch(uint64_t key) {
  const uint32_t v = (last_voxel_ != kNil && key == last_key_) ? last_voxel_ : FindOrInsert(key);
  last_key_ = key;
  last_voxel_ = v;
  MarkDirty(v);
  return v;
}

uint32_t VoxelMap::NewChunk() {
  uint32_t c;
  if (!free_chunks_.empty()) {
    c = free_chunks_.back();
    free_chunks_.pop_back();
  } else {
    c = static_cast<uint32_t>(chunks_.size());
    chunks_.emplace_back();
  }
  chunks_[c].next = kNil;
  return c;
}

// Two passes, each prefetching ahead: keys -> voxels (hash), then the appends (voxels, chunks).
void VoxelMap::Add(uint32_t id, const std::vector<Eigen::Vector3f>& pts) {
  if (slots_.empty()) {
    size_t n = 1024;
    while (n < 8 * pts.size()) n *= 2;
    Rehash(n);
  }
  const size_t n = pts.size();
  keys_.resize(n);
  vox_.resize(n);
  for (size_t i = 0; i < n; ++i) keys_[i] = VoxelKey(pts[i], inv_leaf_);
  for (size_t i = 0; i < n; ++i) {
    if (i + 16 < n) __builtin_prefetch(&slots_[Home(keys_[i + 16], slots_.size() - 1)]);
    const uint64_t key = keys_[i];
    if (last_voxel_ == kNil || key != last_key_) last_voxel_ = FindOrInsert(key);
    last_key_ = key;
    vox_[i] = last_voxel_;
  }
  const bool record = id >= first_live_;
  if (record) kf_voxels_.push_back({id, n, {}});
  for (size_t i = 0; i < n; ++i) {
    if (i + 16 < n) __builtin_prefetch(&voxels_[vox_[i + 16]]);
    if (i + 8 < n) {
      const uint32_t t = voxels_[vox_[i + 8]].tail;
      if (t != kNil) __builtin_prefetch(&chunks_[t]);
    }
    const uint32_t v = vox_[i];
    MarkDirty(v);
    if (record && (kf_voxels_.back().voxels.empty() || kf_voxels_.back().voxels.back() != v))
      kf_voxels_.back().voxels.push_back(v);
    Append(v, id, pts[i]);
  }
}

void VoxelMap::Append(uint32_t v, uint32_t id, const Eigen::Vector3f& p) {
  if (voxels_[v].tail == kNil || voxels_[v].tail_n == kChunk) {
    const uint32_t c = NewChunk();
    Voxel& x = voxels_[v];
    if (x.tail == kNil)
      x.head = c, x.head_off = 0;
    else
      chunks_[x.tail].next = c;
    x.tail = c;
    x.tail_n = 0;
  }
  Voxel& x = voxels_[v];
  Chunk& ch = chunks_[x.tail];
  ch.p[x.tail_n] = p;
  ch.id[x.tail_n] = id;
  ++x.tail_n;
  ++x.count;
}

// Marks the voxels of the dropped keyframes dirty in the order their returns come (as touching
// pts would), from the voxels recorded by Add; pts are hashed only if they are not those returns.
void VoxelMap::DropBefore(uint32_t first_live, const std::vector<Eigen::Vector3f>& pts) {
  first_live_ = std::max(first_live_, first_live);
  size_t n = 0, k = 0;
  while (k < kf_voxels_.size() && kf_voxels_[k].id < first_live_) n += kf_voxels_[k++].n_pts;
  if (n == pts.size()) {
    for (size_t j = 0; j < k; ++j)
      for (uint32_t v : kf_voxels_[j].voxels) MarkDirty(v);
  } else {
    for (const Eigen::Vector3f& p : pts) Touch(VoxelKey(p, inv_leaf_));
  }
  kf_voxels_.erase(kf_voxels_.begin(), kf_voxels_.begin() + k);
}

// Frees the returns of dropped keyframes (the oldest, at the front); true if any.
bool VoxelMap::DropFront(Voxel* v) {
  bool dropped = false;
  while (v->head != kNil) {
    const Chunk& c = chunks_[v->head];
    const uint32_t end = v->head == v->tail ? v->tail_n : kChunk;
    uint32_t i = v->head_off;
    while (i < end && c.id[i] < first_live_) ++i;
    if (i == v->head_off) break;
    dropped = true;
    v->count -= i - v->head_off;
    if (i < end) {
      v->head_off = static_cast<uint8_t>(i);
      break;
    }
    const uint32_t next = v->head == v->tail ? kNil : c.next;
    free_chunks_.push_back(v->head);
    v->head = next;
    v->head_off = 0;
    if (next == kNil) v->tail = kNil, v->tail_n = 0;
  }
  return dropped;
}

void VoxelMap::RemoveVoxel(uint32_t vi) {
  Voxel& v = voxels_[vi];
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
}

// Same arithmetic as VoxelDownsampleIndices: float centroid summed in input order, first
// nearest return on ties.
void VoxelMap::Refresh(uint32_t vi) {
  Voxel& v = voxels_[vi];
  v.dirty = false;
  if (DropFront(&v)) v.sum = Eigen::Vector3f::Zero(), v.summed = 0;
  if (v.count == 0) return RemoveVoxel(vi);
  uint32_t skip = v.summed;  // extend the sum by the returns not in it yet
  Eigen::Vector3f sum = v.sum;
  for (uint32_t c = v.head, off = v.head_off;; c = chunks_[c].next, off = 0) {
    const uint32_t end = c == v.tail ? v.tail_n : kChunk;
    if (skip >= end - off) {
      skip -= end - off;
    } else {
      const Chunk& ch = chunks_[c];
      for (uint32_t i = off + skip; i < end; ++i) sum += ch.p[i];
      skip = 0;
    }
    if (c == v.tail) break;
  }
  v.sum = sum;
  v.summed = v.count;
  const Eigen::Vector3f* best_p = &chunks_[v.head].p[v.head_off];
  if (v.count > 1) {
    Eigen::Vector3f ctr = sum;
    ctr /= static_cast<float>(v.count);
    float best = std::numeric_limits<float>::max();
    for (uint32_t c = v.head, off = v.head_off;; c = chunks_[c].next, off = 0) {
      const Chunk& ch = chunks_[c];
      const uint32_t end = c == v.tail ? v.tail_n : kChunk;
      for (uint32_t i = off; i < end; ++i) {
        const float d2 = (ch.p[i] - ctr).squaredNorm();
        if (d2 < best) best = d2, best_p = &ch.p[i];
      }
      if (c == v.tail) break;
    }
  }
  if (v.out < 0) {
    v.out = static_cast<int32_t>(out_.size());
    out_.push_back(*best_p);
    out_voxel_.push_back(vi);
  } else {
    out_[v.out] = *best_p;
  }
}

const std::vector<Eigen::Vector3f>& VoxelMap::Points() {
  const size_t n = dirty_.size();
  for (size_t k = 0; k < n; ++k) {
    if (k + 8 < n) __builtin_prefetch(&voxels_[dirty_[k + 8]]);
    if (k + 4 < n) {
      const uint32_t h = voxels_[dirty_[k + 4]].head;
      if (h != kNil)  // every line of the head chunk
        for (size_t b = 0; b < sizeof(Chunk); b += 64)
          __builtin_prefetch(reinterpret_cast<const char*>(&chunks_[h]) + b);
    }
    const uint32_t v = dirty_[k];
    if (voxels_[v].dirty) Refresh(v);
  }
  dirty_.clear();
  return out_;
}

}  // namespace p3::lidar
