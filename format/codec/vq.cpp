#include "format/codec/vq.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "format/core/parallel.h"
#include "format/core/random.h"

namespace slf::codec {
namespace {

double uniform01(uint64_t& state) { return double(splitmix64(state) >> 11) * 0x1.0p-53; }

uint32_t pack(const int16_t* v, int channels) {
  uint32_t key = 0;
  for (int c = 0; c < channels; ++c) key = (key << 8) | uint32_t(uint8_t(v[c] + 128));
  return key;
}

struct Distinct {
  std::vector<double> point;  // n * channels
  std::vector<int16_t> ipoint;
  std::vector<double> weight;
};

double dist2(const double* a, const double* b, int channels) {
  double d = 0;
  for (int c = 0; c < channels; ++c) d += (a[c] - b[c]) * (a[c] - b[c]);
  return d;
}

constexpr int64_t kChunk = 2048;

// Calls visit(i, point i) for every distinct point, in chunks spread over the threads.
template <typename Visit>
void for_each_point(const Distinct& d, int channels, int threads, Visit&& visit) {
  const int64_t n = int64_t(d.weight.size());
  parallel_for(0, (n + kChunk - 1) / kChunk, [&](int64_t chunk) {
    const int64_t end = std::min(n, (chunk + 1) * kChunk);
    for (int64_t i = chunk * kChunk; i < end; ++i) visit(size_t(i), &d.point[size_t(i) * channels]);
  }, threads);
}

// assignment[i] = nearest centre (lowest index on ties), best[i] = its squared distance.
// The reference search: every centre for every point.
void assign_exhaustive(const Distinct& d, const std::vector<double>& centres, int k, int channels,
                       std::vector<int>& assignment, std::vector<double>& best, int threads) {
  for_each_point(d, channels, threads, [&](size_t i, const double* p) {
    double bd = std::numeric_limits<double>::infinity();
    int bi = 0;
    for (int j = 0; j < k; ++j) {
      const double dd = dist2(p, &centres[size_t(j) * channels], channels);
      if (dd < bd) { bd = dd; bi = j; }
    }
    assignment[i] = bi;
    best[i] = bd;
  });
}

// The same result as assign_exhaustive, bit for bit, visiting fewer centres. Centres are
// sorted along the channel where they spread widest; each point starts from its previous
// centre (assignment[i], -1 for none) and scans outward from its own coordinate on that
// axis, stopping in each direction once the axis term alone exceeds the best distance.
// Exact because the term is computed as dist2 computes it, and a rounded sum of
// non-negative terms is never below any of its terms (rounding is monotone): a skipped
// centre's dist2 exceeds the best. Scanning out of index order, a tie goes to the lower
// index, so the winner is the lowest-index minimum, as in the exhaustive scan.
void assign_pruned(const Distinct& d, const std::vector<double>& centres, int k, int channels,
                   std::vector<int>& assignment, std::vector<double>& best, int threads) {
  int axis = 0;
  double widest = -1;
  for (int c = 0; c < channels; ++c) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int j = 0; j < k; ++j) {
      lo = std::min(lo, centres[size_t(j) * channels + c]);
      hi = std::max(hi, centres[size_t(j) * channels + c]);
    }
    if (hi - lo > widest) { widest = hi - lo; axis = c; }
  }
  std::vector<int> order(static_cast<size_t>(k));
  for (int j = 0; j < k; ++j) order[size_t(j)] = j;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return centres[size_t(a) * channels + axis] < centres[size_t(b) * channels + axis];
  });
  std::vector<double> key(static_cast<size_t>(k)), sorted(size_t(k) * channels);
  for (int s = 0; s < k; ++s) {
    const double* c = &centres[size_t(order[size_t(s)]) * channels];
    key[size_t(s)] = c[axis];
    std::copy(c, c + channels, &sorted[size_t(s) * channels]);
  }
  for_each_point(d, channels, threads, [&](size_t i, const double* p) {
    double bd = std::numeric_limits<double>::infinity();
    int bi = assignment[i];
    if (bi >= 0 && bi < k) bd = dist2(p, &centres[size_t(bi) * channels], channels);
    else bi = 0;
    auto consider = [&](size_t s) {
      const double dd = dist2(p, &sorted[s * channels], channels);
      const int j = order[s];
      if (dd < bd || (dd == bd && j < bi)) { bd = dd; bi = j; }
    };
    const double x = p[axis];
    const size_t start = size_t(std::lower_bound(key.begin(), key.end(), x) - key.begin());
    for (size_t s = start; s < size_t(k); ++s) {
      if ((x - key[s]) * (x - key[s]) > bd) break;
      consider(s);
    }
    for (size_t s = start; s-- > 0;) {
      if ((x - key[s]) * (x - key[s]) > bd) break;
      consider(s);
    }
    assignment[i] = bi;
    best[i] = bd;
  });
}

void assign(NearestSearch search, const Distinct& d, const std::vector<double>& centres, int k,
            int channels, std::vector<int>& assignment, std::vector<double>& best, int threads) {
  if (search == NearestSearch::kExhaustive)
    assign_exhaustive(d, centres, k, channels, assignment, best, threads);
  else
    assign_pruned(d, centres, k, channels, assignment, best, threads);
}

// Stable LSD radix sort on the low `bytes` bytes of key(element), one byte a pass: the
// packed keys are channels bytes wide, and distinct-vector sorting was the largest part of
// the colour-table time. Stable, so pairs (key, input index) come out exactly as std::sort
// orders them.
template <typename T, typename Key>
void radix_sort(std::vector<T>& v, int bytes, Key key) {
  std::vector<T> out(v.size());
  for (int b = 0; b < bytes; ++b) {
    const int shift = 8 * b;
    size_t start[257] = {};
    for (const T& e : v) ++start[((key(e) >> shift) & 0xFFu) + 1];
    for (int i = 0; i < 256; ++i) start[i + 1] += start[i];
    for (const T& e : v) out[start[(key(e) >> shift) & 0xFFu]++] = e;
    v.swap(out);
  }
}

}  // namespace

int64_t count_distinct(const std::vector<WeightedVector>& vectors, int channels) {
  std::vector<uint32_t> keys(vectors.size());
  for (size_t i = 0; i < vectors.size(); ++i) keys[i] = pack(vectors[i].v, channels);
  radix_sort(keys, channels, [](uint32_t k) { return k; });
  return std::unique(keys.begin(), keys.end()) - keys.begin();
}

namespace {

// Distinct vectors in ascending key order with summed weights; distinct_of maps inputs.
Distinct make_distinct(const std::vector<WeightedVector>& vectors, int channels,
                       std::vector<uint32_t>& distinct_of) {
  std::vector<std::pair<uint32_t, uint32_t>> keyed(vectors.size());
  for (size_t i = 0; i < vectors.size(); ++i) keyed[i] = {pack(vectors[i].v, channels), uint32_t(i)};
  radix_sort(keyed, channels, [](const std::pair<uint32_t, uint32_t>& e) { return e.first; });
  Distinct d;
  distinct_of.assign(vectors.size(), 0);
  for (size_t i = 0; i < keyed.size(); ++i) {
    const WeightedVector& wv = vectors[keyed[i].second];
    if (i == 0 || keyed[i].first != keyed[i - 1].first) {
      for (int c = 0; c < channels; ++c) {
        d.point.push_back(wv.v[c]);
        d.ipoint.push_back(wv.v[c]);
      }
      d.weight.push_back(0);
    }
    d.weight.back() += double(wv.weight);
    distinct_of[keyed[i].second] = uint32_t(d.weight.size() - 1);
  }
  return d;
}

// Lloyd steps from `centres` (k * channels), rounding, final assignment.
void refine(const Distinct& d, const std::vector<uint32_t>& distinct_of, std::vector<double> centres,
            int channels, int lo, int hi, int iterations, int threads, NearestSearch search,
            Codebook& book) {
  const int64_t n = int64_t(d.weight.size());
  const int k = int(centres.size()) / channels;
  std::vector<double> best(size_t(n), std::numeric_limits<double>::infinity());
  std::vector<int> assignment(size_t(n), -1);
  std::vector<int> previous;
  std::vector<double> sums(size_t(k) * channels);
  std::vector<double> mass(static_cast<size_t>(k));
  for (int it = 0; it < iterations; ++it) {
    previous = assignment;
    assign(search, d, centres, k, channels, assignment, best, threads);
    if (it > 0 && assignment == previous) break;
    std::fill(sums.begin(), sums.end(), 0.0);
    std::fill(mass.begin(), mass.end(), 0.0);
    for (int64_t i = 0; i < n; ++i) {
      const int a = assignment[size_t(i)];
      mass[size_t(a)] += d.weight[size_t(i)];
      for (int c = 0; c < channels; ++c)
        sums[size_t(a) * channels + c] += d.weight[size_t(i)] * d.point[size_t(i) * channels + c];
    }
    for (int j = 0; j < k; ++j) {
      if (mass[size_t(j)] > 0) {
        for (int c = 0; c < channels; ++c)
          centres[size_t(j) * channels + c] = sums[size_t(j) * channels + c] / mass[size_t(j)];
        continue;
      }
      // Empty cluster: move it onto the point with the largest weighted error.
      int64_t worst = 0;
      double worst_score = -1;
      for (int64_t i = 0; i < n; ++i) {
        const double s = d.weight[size_t(i)] * best[size_t(i)];
        if (s > worst_score) { worst_score = s; worst = i; }
      }
      for (int c = 0; c < channels; ++c)
        centres[size_t(j) * channels + c] = d.point[size_t(worst) * channels + c];
      best[size_t(worst)] = 0;
      ++book.empty_clusters_moved;
    }
  }

  // Round to the integer grid the file stores, then map every point to its nearest entry.
  book.entries.resize(size_t(k) * channels);
  for (size_t i = 0; i < book.entries.size(); ++i) {
    const double r = std::round(centres[i]);  // std::round: halves away from zero
    book.entries[i] = int16_t(std::clamp(r, double(lo), double(hi)));
    centres[i] = book.entries[i];
  }
  assign(search, d, centres, k, channels, assignment, best, threads);
  book.index.resize(distinct_of.size());
  for (size_t i = 0; i < distinct_of.size(); ++i) book.index[i] = uint16_t(assignment[distinct_of[i]]);
}

}  // namespace

Codebook refine_codebook(const std::vector<WeightedVector>& vectors, int channels,
                         const std::vector<int16_t>& initial, int lo, int hi, int iterations,
                         int threads, NearestSearch search) {
  Codebook book;
  if (vectors.empty() || initial.empty()) return book;
  std::vector<uint32_t> distinct_of;
  const Distinct d = make_distinct(vectors, channels, distinct_of);
  refine(d, distinct_of, std::vector<double>(initial.begin(), initial.end()), channels, lo, hi,
         iterations, threads, search, book);
  return book;
}

Codebook build_codebook(const std::vector<WeightedVector>& vectors, int channels, int k,
                        int lo, int hi, uint64_t seed, int iterations, int threads,
                        NearestSearch search) {
  Codebook book;
  book.index.resize(vectors.size());
  if (vectors.empty() || k <= 0) return book;
  std::vector<uint32_t> distinct_of;
  const Distinct d = make_distinct(vectors, channels, distinct_of);
  const int64_t n = int64_t(d.weight.size());

  if (n <= k) {
    book.entries = d.ipoint;
    for (size_t i = 0; i < vectors.size(); ++i) book.index[i] = uint16_t(distinct_of[i]);
    return book;
  }

  // k-means++ seeding: each new centre drawn with probability weight * D^2.
  uint64_t rng = seed;
  std::vector<double> centres;
  centres.reserve(size_t(k) * channels);
  std::vector<double> best(size_t(n), std::numeric_limits<double>::infinity());
  auto draw = [&](auto score) {
    double total = 0;
    for (int64_t i = 0; i < n; ++i) total += score(i);
    const double target = uniform01(rng) * total;
    double acc = 0;
    int64_t pick = -1;
    for (int64_t i = 0; i < n; ++i) {
      const double s = score(i);
      if (s <= 0) continue;
      pick = i;  // last positive-score item: guards against rounding at the end
      acc += s;
      if (acc > target) break;
    }
    return pick;
  };
  auto add_centre = [&](int64_t i) {
    const double* p = &d.point[size_t(i) * channels];
    centres.insert(centres.end(), p, p + channels);
    for (int64_t m = 0; m < n; ++m)
      best[size_t(m)] = std::min(best[size_t(m)], dist2(&d.point[size_t(m) * channels], p, channels));
  };
  add_centre(draw([&](int64_t i) { return d.weight[size_t(i)]; }));
  for (int j = 1; j < k; ++j) {
    // Distinct points not yet chosen have D^2 >= 1, so a pick always exists while j < n.
    add_centre(draw([&](int64_t i) { return d.weight[size_t(i)] * best[size_t(i)]; }));
  }

  refine(d, distinct_of, std::move(centres), channels, lo, hi, iterations, threads, search, book);
  return book;
}

}  // namespace slf::codec
