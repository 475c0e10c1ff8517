// Internal: weighted k-means vector quantisation of coefficient vectors (spec/codec.md §5).
#pragma once

#include <cstdint>
#include <vector>

namespace slf::codec {

// A coefficient vector in interpreted value space (averages 0..255, details -127..127),
// with the pixel-domain weight of its squared error.
struct WeightedVector {
  int16_t v[4] = {0, 0, 0, 0};
  int64_t weight = 1;
};

struct Codebook {
  std::vector<int16_t> entries;   // k * channels values, each inside [lo, hi]
  std::vector<uint16_t> index;    // per input vector: its entry
  int empty_clusters_moved = 0;   // how often the empty-cluster rule fired (for tests)
};

// Quantises `vectors` to at most `k` entries. If there are <= k distinct vectors the
// codebook holds exactly the distinct vectors (ascending lexicographic order) and every
// vector maps to itself. Otherwise: k-means++ seeding (weighted D^2 sampling driven by
// splitmix64(seed)), `iterations` Lloyd steps on the distinct vectors (ties go to the lowest
// entry; an empty cluster takes the vector with the largest weighted error), centroids
// rounded half away from zero and clamped to [lo, hi], and a final nearest-entry
// assignment in integer space. Deterministic; output does not depend on `threads`.
//
// `search` picks how each nearest entry is found; both give the same codebook bit for bit
// (kExhaustive, every entry for every vector, is kept as the reference for tests and
// bench_codec's baseline).
enum class NearestSearch { kExhaustive, kPruned };

// Number of distinct vectors (first `channels` components).
int64_t count_distinct(const std::vector<WeightedVector>& vectors, int channels);

Codebook build_codebook(const std::vector<WeightedVector>& vectors, int channels, int k,
                        int lo, int hi, uint64_t seed, int iterations, int threads,
                        NearestSearch search = NearestSearch::kPruned);

// The Lloyd stage of build_codebook alone, from given initial centres (k * channels values,
// any k >= 1; they need not be data points): exposed so tests can force empty clusters.
Codebook refine_codebook(const std::vector<WeightedVector>& vectors, int channels,
                         const std::vector<int16_t>& initial, int lo, int hi, int iterations,
                         int threads, NearestSearch search = NearestSearch::kPruned);

}  // namespace slf::codec
