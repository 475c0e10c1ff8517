#include "format/codec/vq.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "tests/codec/codec_test_util.h"

namespace slf::codec {
namespace {

using testing_codec::lcg;

std::vector<WeightedVector> random_vectors(size_t n, int lo, int hi, uint64_t seed) {
  std::vector<WeightedVector> v(n);
  uint64_t s = seed;
  for (WeightedVector& w : v) {
    for (int c = 0; c < 4; ++c) w.v[c] = int16_t(lo + int(lcg(s) % uint64_t(hi - lo + 1)));
    w.weight = int64_t(1) << (2 * (1 + lcg(s) % 3));
  }
  return v;
}

int64_t d2(const WeightedVector& v, const std::vector<int16_t>& e, size_t j, int ch) {
  int64_t d = 0;
  for (int c = 0; c < ch; ++c) d += int64_t(v.v[c] - e[j * ch + c]) * (v.v[c] - e[j * ch + c]);
  return d;
}

// Entries in range, indices valid, and each vector mapped to its nearest entry.
void expect_valid(const Codebook& b, const std::vector<WeightedVector>& v, int ch, int k, int lo, int hi) {
  ASSERT_EQ(b.index.size(), v.size());
  ASSERT_EQ(b.entries.size() % size_t(ch), 0u);
  const size_t entries = b.entries.size() / size_t(ch);
  EXPECT_LE(entries, size_t(k));
  for (int16_t e : b.entries) ASSERT_TRUE(e >= lo && e <= hi);
  for (size_t i = 0; i < v.size(); ++i) {
    ASSERT_LT(b.index[i], entries);
    int64_t best = std::numeric_limits<int64_t>::max();
    for (size_t j = 0; j < entries; ++j) best = std::min(best, d2(v[i], b.entries, j, ch));
    ASSERT_EQ(d2(v[i], b.entries, b.index[i], ch), best) << i;
  }
}

TEST(Vq, FewDistinctVectorsAreKeptExactly) {
  std::vector<WeightedVector> v = random_vectors(500, -3, -2, 1);  // at most 2^3 distinct in RGB
  const Codebook b = build_codebook(v, 3, 256, -127, 127, 7, 16, 1);
  EXPECT_EQ(int64_t(b.entries.size() / 3), count_distinct(v, 3));
  for (size_t i = 0; i < v.size(); ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(b.entries[size_t(b.index[i]) * 3 + c], v[i].v[c]);
  // Ascending lexicographic order.
  for (size_t j = 1; j < b.entries.size() / 3; ++j)
    EXPECT_TRUE(std::lexicographical_compare(&b.entries[(j - 1) * 3], &b.entries[(j - 1) * 3 + 3],
                                             &b.entries[j * 3], &b.entries[j * 3 + 3]));
}

TEST(Vq, KMeansIsValidDeterministicAndThreadIndependent) {
  for (int ch : {3, 4}) {
    const std::vector<WeightedVector> v = random_vectors(6000, -127, 127, 2 + uint64_t(ch));
    const Codebook ref = build_codebook(v, ch, 200, -127, 127, 42, 8, 1);
    expect_valid(ref, v, ch, 200, -127, 127);
    for (int threads : {2, 3}) {
      const Codebook b = build_codebook(v, ch, 200, -127, 127, 42, 8, threads);
      EXPECT_EQ(b.entries, ref.entries);
      EXPECT_EQ(b.index, ref.index);
    }
    const Codebook other = build_codebook(v, ch, 200, -127, 127, 43, 8, 1);
    EXPECT_NE(other.entries, ref.entries);  // the seed matters
  }
}

TEST(Vq, EmptyClustersAreMovedOntoTheWorstVector) {
  // Two tight groups; the third initial centre is far from everything, so it starts empty.
  std::vector<WeightedVector> v;
  for (int i = 0; i < 50; ++i) {
    WeightedVector w;
    const int base = i % 2 ? 10 : 200;
    for (int c = 0; c < 3; ++c) w.v[c] = int16_t(base + i % 5);
    w.weight = 4;
    v.push_back(w);
  }
  const std::vector<int16_t> initial = {10, 10, 10, 200, 200, 200, 100, 0, 255};
  const Codebook b = refine_codebook(v, 3, initial, 0, 255, 10, 1);
  EXPECT_GE(b.empty_clusters_moved, 1);
  expect_valid(b, v, 3, 3, 0, 255);
  // The moved centre now serves some vectors: all three entries are used.
  std::vector<int> used(3, 0);
  for (uint16_t i : b.index) used[i] = 1;
  EXPECT_EQ(used, std::vector<int>({1, 1, 1}));
}

TEST(Vq, CentresAreClampedToTheSideRange) {
  std::vector<WeightedVector> v = random_vectors(3000, 120, 127, 5);
  const Codebook b = build_codebook(v, 3, 16, -127, 127, 1, 16, 1);
  expect_valid(b, v, 3, 16, -127, 127);
  const Codebook z = build_codebook({}, 3, 16, -127, 127, 1, 16, 1);
  EXPECT_TRUE(z.entries.empty());
}

// The pruned nearest-entry search must give the exhaustive search's codebook bit for bit
// (the encoder's output bytes depend on it): many ties (small ranges, integer entries),
// clustered and spread data, both channel counts, seeding and forced empty clusters.
TEST(Vq, PrunedSearchIsBitIdenticalToExhaustive) {
  struct Case { size_t n; int lo, hi, k, iterations; };
  const Case cases[] = {{4000, -127, 127, 192, 16}, {4000, 0, 255, 64, 4}, {3000, -4, 4, 100, 16},
                        {2500, 120, 127, 16, 16}, {5000, -20, 20, 256, 8}, {800, 0, 255, 255, 0}};
  uint64_t seed = 11;
  for (const Case& c : cases) {
    for (int ch : {3, 4}) {
      std::vector<WeightedVector> v = random_vectors(c.n, c.lo, c.hi, ++seed);
      // Half the vectors near a few cluster centres, so clusters are tight and unequal.
      for (size_t i = 0; i < v.size(); i += 2)
        for (int k = 0; k < 4; ++k)
          v[i].v[k] = int16_t(std::clamp(v[i].v[k] / 8 * 8 + int(i % 3), c.lo, c.hi));
      const Codebook ref = build_codebook(v, ch, c.k, c.lo, c.hi, seed, c.iterations, 2,
                                          NearestSearch::kExhaustive);
      const Codebook fast = build_codebook(v, ch, c.k, c.lo, c.hi, seed, c.iterations, 2,
                                           NearestSearch::kPruned);
      ASSERT_EQ(fast.entries, ref.entries) << c.n << " " << ch;
      ASSERT_EQ(fast.index, ref.index) << c.n << " " << ch;
      EXPECT_EQ(fast.empty_clusters_moved, ref.empty_clusters_moved);
    }
  }
  // Initial centres stacked on one point and far outside the data: empty clusters, ties.
  std::vector<WeightedVector> v = random_vectors(2000, 0, 40, 99);
  std::vector<int16_t> initial;
  for (int j = 0; j < 24; ++j)
    for (int c = 0; c < 3; ++c) initial.push_back(int16_t(j < 12 ? 20 : 255 - j));
  const Codebook ref = refine_codebook(v, 3, initial, 0, 255, 12, 1, NearestSearch::kExhaustive);
  const Codebook fast = refine_codebook(v, 3, initial, 0, 255, 12, 1, NearestSearch::kPruned);
  EXPECT_GE(ref.empty_clusters_moved, 1);
  EXPECT_EQ(fast.entries, ref.entries);
  EXPECT_EQ(fast.index, ref.index);
  EXPECT_EQ(fast.empty_clusters_moved, ref.empty_clusters_moved);
}

}  // namespace
}  // namespace slf::codec
