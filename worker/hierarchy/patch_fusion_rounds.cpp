#include "hierarchy/patch_fusion_rounds.h"

#include <atomic>

namespace stipple::fusion {
namespace {

constexpr int kMaxGroup = 9;      // fuse_count + 1 members at most in the parallel rounds
constexpr int kReadCap = 120;     // cells a slot records; more -> it waits (unless it is first)
constexpr size_t kWindow = 8192;  // seeds per round (fixed: the result never depends on it)
constexpr int64_t kSlotChunk = 256;
constexpr int64_t kBlock = 128;  // seeds one thread speculates in order (see Round)

// Squared diagonal of the union of two boxes.
float span_with(const Box& a, const Box& b) {
  float s = 0;
  for (int k = 0; k < 3; ++k) {
    const float e = std::max(a.hi[k], b.hi[k]) - std::min(a.lo[k], b.lo[k]);
    s += e * e;
  }
  return s;
}

// The group of `seed` on the current claims; `taken(c)` says whether c is claimed already. Calls
// read(c) for every cell whose claim it looks at (the seed and the neighbours of its sources).
template <class Taken, class Read>
int grow(const PatchLevel& cur, const std::vector<Box>& box, const PatchHierarchyParams& p,
         uint32_t seed, uint32_t* group, Taken&& taken, Read&& read) {
  int size = 1, recorded = 0;
  group[0] = seed;
  read(seed);
  Box b = box[seed];
  for (int f = 0; f < p.fuse_count; ++f) {
    const int sources = p.grow_group ? size : 1;
    for (; recorded < sources; ++recorded) {
      const uint32_t q = group[recorded];
      for (uint32_t e = cur.neighbour_offset[q]; e < cur.neighbour_offset[q + 1]; ++e)
        read(cur.neighbour[e]);
    }
    uint32_t best = kFree;
    float best_span = 0;
    for (int g = 0; g < sources; ++g) {
      const uint32_t q = group[g];
      for (uint32_t e = cur.neighbour_offset[q]; e < cur.neighbour_offset[q + 1]; ++e) {
        const uint32_t c = cur.neighbour[e];
        if (taken(c, group, size)) continue;
        const float s = span_with(b, box[c]);
        if (best == kFree || s < best_span || (s == best_span && c < best)) {
          best = c;
          best_span = s;
        }
      }
    }
    if (best == kFree) break;
    group[size++] = best;
    b.add(box[best]);
  }
  return size;
}

enum State : uint8_t { kCommit, kSkip, kDefer, kUndecided };

struct Slot {
  uint32_t seed = 0;
  int size = 0, reads = 0;  // size 0: claimed by an earlier seed of its own block
  bool overflow = false, fresh = false;
  uint32_t group[kMaxGroup];
  uint32_t read[kReadCap];
  std::vector<uint32_t>
      held;  // cells in resB for it: a deferred seed's ball, a skipped one's group
};

void write_min(std::vector<uint32_t>& res, uint32_t c, uint32_t v) {
  std::atomic_ref<uint32_t> r(res[c]);
  uint32_t old = r.load(std::memory_order_relaxed);
  while (v < old && !r.compare_exchange_weak(old, v, std::memory_order_relaxed)) {
  }
}
uint32_t load(const std::vector<uint32_t>& res, uint32_t c) {
  return std::atomic_ref<const uint32_t>(res[c]).load(std::memory_order_relaxed);
}
void clear(std::vector<uint32_t>& res, uint32_t c) {
  std::atomic_ref<uint32_t>(res[c]).store(kFree, std::memory_order_relaxed);
}

// Every cell within `radius` steps of seed: all a seed can ever read or claim, whatever the
// claims around it (its members lie within fuse_count steps, and it reads their neighbours).
void ball(const PatchLevel& cur, uint32_t seed, int radius, std::vector<uint32_t>& out) {
  out.assign(1, seed);
  size_t from = 0;
  for (int r = 0; r < radius; ++r) {
    const size_t to = out.size();
    for (size_t i = from; i < to; ++i)
      for (uint32_t e = cur.neighbour_offset[out[i]]; e < cur.neighbour_offset[out[i] + 1]; ++e)
        out.push_back(cur.neighbour[e]);
    std::sort(out.begin() + long(to), out.end());
    out.erase(std::unique(out.begin() + long(to), out.end()), out.end());
    from = to;
  }
}

// The claims made by the earlier seeds of one block: an open-addressing set, cleared per block.
class BlockClaims {
 public:
  BlockClaims() : cell_(kSize, kFree) {}
  void insert(uint32_t c) {
    size_t h = slot(c);
    while (cell_[h] != kFree && cell_[h] != c) h = (h + 1) & (kSize - 1);
    if (cell_[h] == kFree) used_.push_back(h);
    cell_[h] = c;
  }
  bool contains(uint32_t c) const {
    for (size_t h = slot(c); cell_[h] != kFree; h = (h + 1) & (kSize - 1))
      if (cell_[h] == c) return true;
    return false;
  }
  void reset() {
    for (size_t h : used_) cell_[h] = kFree;
    used_.clear();
  }

 private:
  static constexpr size_t kSize = 4096;  // > 2 x kBlock x kMaxGroup
  static size_t slot(uint32_t c) { return (c * 2654435761u) & (kSize - 1); }
  std::vector<uint32_t> cell_;
  std::vector<size_t> used_;
};

// One round over a window of seeds cut into blocks of kBlock: each block runs the serial
// algorithm on the claims before the window plus its own (so neighbours that follow one another
// in the area order, the common case, do not conflict); then the decision below.
class Round {
 public:
  Round(const PatchLevel& cur, const std::vector<Box>& box, const PatchHierarchyParams& p,
        ThreadPool& pool, std::vector<Slot>& slots, size_t n, std::vector<uint32_t>& resW,
        std::vector<uint32_t>& resB)
      : cur_(cur),
        box_(box),
        p_(p),
        pool_(pool),
        slots_(slots),
        n_(n),
        resW_(resW),
        resB_(resB),
        state_(n, kCommit),
        next_(n, kCommit) {}

  void speculate(const std::vector<uint32_t>& claim) {
    pool_.parallel_for(int64_t(n_), kBlock, [&](int64_t b, int64_t e, int64_t) {
      thread_local BlockClaims mine;
      mine.reset();
      for (int64_t i = b; i < e; ++i) {
        Slot& s = slots_[i];
        s.reads = 0;
        s.overflow = false;
        auto read = [&](uint32_t c) {
          if (s.reads < kReadCap) {
            s.read[s.reads++] = c;
          } else {
            s.overflow = true;
          }
        };
        if (mine.contains(s.seed)) {
          s.size = 0;
          read(s.seed);
          continue;
        }
        s.size = grow(
            cur_, box_, p_, s.seed, s.group,
            [&](uint32_t c, const uint32_t* g, int size) {
              return claim[c] != kFree || mine.contains(c) || std::find(g, g + size, c) != g + size;
            },
            read);
        for (int k = 0; k < s.size; ++k) mine.insert(s.group[k]);
      }
    });
  }

  // Commit: the speculation is the serial result. Skip: an earlier commit claims the seed. Defer:
  // wait for the next round. A slot commits when no earlier block may have written what it read
  // (resW, the min rank writing each cell) and no earlier non-committed slot may (resB: the balls
  // of deferred slots, the groups a skipped slot only pretended to claim).
  const std::vector<uint8_t>& decide() {
    each([&](uint32_t i) {
      for (int k = 0; k < slots_[i].size; ++k) write_min(resW_, slots_[i].group[k], i);
    });
    each([&](uint32_t i) {
      const Slot& s = slots_[i];
      const uint32_t block = i - i % uint32_t(kBlock);
      bool ok = i == 0 || !s.overflow;
      for (int k = 0; ok && k < s.reads; ++k) ok = load(resW_, s.read[k]) >= block;
      state_[i] = ok ? kCommit : kUndecided;
    });
    for (bool changed = true; changed;) changed = settle();
    return state_;
  }

 private:
  bool settle() {
    each([&](uint32_t i) {
      Slot& s = slots_[i];
      next_[i] = state_[i];
      s.fresh = false;
      if (state_[i] != kUndecided) return;
      const uint32_t u = load(resW_, s.seed);
      next_[i] = u < i - i % uint32_t(kBlock) && state_[u] == kCommit ? kSkip : kDefer;
      s.fresh = true;
    });
    each([&](uint32_t i) {
      Slot& s = slots_[i];
      if (!s.fresh) return;
      if (next_[i] == kDefer) {
        ball(cur_, s.seed, p_.grow_group ? p_.fuse_count : 1, s.held);
      } else {
        s.held.assign(s.group, s.group + s.size);
      }
      for (uint32_t c : s.held) write_min(resB_, c, i);
    });
    std::atomic<bool> changed{false};
    each([&](uint32_t i) {
      const Slot& s = slots_[i];
      state_[i] = next_[i];
      bool ok = true;
      if (next_[i] == kCommit) {
        for (int k = 0; ok && k < s.reads; ++k) ok = load(resB_, s.read[k]) >= i;
      } else if (next_[i] == kSkip) {
        ok = next_[load(resW_, s.seed)] == kCommit;
      }
      if (!ok) {
        state_[i] = kUndecided;
        changed.store(true, std::memory_order_relaxed);
      }
    });
    return changed.load();
  }
  template <class F>
  void each(F&& f) {
    pool_.parallel_for(int64_t(n_), kSlotChunk, [&](int64_t b, int64_t e, int64_t) {
      for (int64_t i = b; i < e; ++i) f(uint32_t(i));
    });
  }
  const PatchLevel& cur_;
  const std::vector<Box>& box_;
  const PatchHierarchyParams& p_;
  ThreadPool& pool_;
  std::vector<Slot>& slots_;
  size_t n_;
  std::vector<uint32_t>&resW_, &resB_;
  std::vector<uint8_t> state_, next_;
};

}  // namespace

std::vector<uint32_t> fuse_serial(const PatchLevel& cur, const std::vector<Box>& box,
                                  const std::vector<uint32_t>& order,
                                  const PatchHierarchyParams& p) {
  std::vector<uint32_t> claim(cur.size(), kFree);
  std::vector<uint32_t> group(size_t(std::max(0, p.fuse_count)) + 1);
  auto taken = [&](uint32_t c, const uint32_t* g, int size) {
    return claim[c] != kFree || std::find(g, g + size, c) != g + size;
  };
  for (uint32_t seed : order) {
    if (claim[seed] != kFree) continue;
    const int size = grow(cur, box, p, seed, group.data(), taken, [](uint32_t) {});
    for (int k = 0; k < size; ++k) claim[group[k]] = seed;
  }
  return claim;
}

std::vector<uint32_t> fuse_parallel(const PatchLevel& cur, const std::vector<Box>& box,
                                    const std::vector<uint32_t>& order,
                                    const PatchHierarchyParams& p, ThreadPool& pool) {
  if (p.fuse_count + 1 > kMaxGroup || p.fuse_count < 0) return fuse_serial(cur, box, order, p);
  const size_t n = cur.size();
  std::vector<uint32_t> claim(n, kFree), resW(n, kFree), resB(n, kFree);
  // A window much smaller than the level keeps its seeds apart: the area order follows contours
  // of the face area over the surface, and a wide window packs seeds along them that depend on
  // one another (n / 1600: ~7% of the horse's seeds wait a round; n / 200: 36%).
  const size_t window = std::clamp<size_t>(n / 1600, size_t(kBlock), kWindow);
  std::vector<Slot> slots(window);

  std::vector<uint32_t> pending, seeds;
  size_t next = 0;
  for (;;) {
    seeds.clear();
    for (uint32_t s : pending)
      if (claim[s] == kFree) seeds.push_back(s);
    for (; seeds.size() < window && next < order.size(); ++next)
      if (claim[order[next]] == kFree) seeds.push_back(order[next]);
    if (seeds.empty()) break;
    const size_t w = seeds.size();
    for (size_t i = 0; i < w; ++i) slots[i].seed = seeds[i];
    Round round(cur, box, p, pool, slots, w, resW, resB);
    round.speculate(claim);
    const std::vector<uint8_t>& state = round.decide();
    pending.clear();
    for (size_t i = 0; i < w; ++i)
      if (state[i] == kDefer) pending.push_back(slots[i].seed);

    pool.parallel_for(int64_t(w), kSlotChunk, [&](int64_t b, int64_t e, int64_t) {
      for (int64_t i = b; i < e; ++i) {
        Slot& s = slots[i];
        if (state[i] == kCommit)
          for (int k = 0; k < s.size; ++k) claim[s.group[k]] = s.seed;
        for (int k = 0; k < s.size; ++k) clear(resW, s.group[k]);
        if (state[i] == kDefer || state[i] == kSkip)
          for (uint32_t c : s.held) clear(resB, c);
      }
    });
  }
  return claim;
}

}  // namespace stipple::fusion
