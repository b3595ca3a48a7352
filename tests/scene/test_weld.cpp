// weld_points() and weld_corners() against a brute-force weld: two points share an id exactly
// when all three coordinates compare equal (-0 == +0), ids follow the lexicographic value order,
// first[] holds the smallest point of each id; NaNs weld by bit pattern; bad indices refused.
#include <cullkit/scene/weld.hpp>

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {
namespace {

// Coordinates from a small set so that many points coincide, with both zeros and negatives.
std::vector<glm::vec3> random_points(std::size_t n, std::uint32_t seed) {
  const float values[] = {-3.5f, -1.0f, -0.0f, 0.0f, 1e-30f, 1.0f, 2.25f, 1e30f};
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, 7);
  std::vector<glm::vec3> p(n);
  for (glm::vec3& v : p) v = {values[pick(rng)], values[pick(rng)], values[pick(rng)]};
  return p;
}

// Brute force: value-lexicographic comparison with the language's float compare.
bool less(const glm::vec3& a, const glm::vec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}
bool same(const glm::vec3& a, const glm::vec3& b) {
  return a.x == b.x && a.y == b.y && a.z == b.z;
}

void expect_weld_of(const std::vector<glm::vec3>& pts, const std::vector<std::uint32_t>& ids,
                    const std::vector<std::uint32_t>& first) {
  ASSERT_EQ(ids.size(), pts.size());
  for (std::size_t a = 0; a < pts.size(); ++a) {
    ASSERT_LT(ids[a], first.size());
    EXPECT_LE(first[ids[a]], a) << "first[] is the smallest point of its id";
    EXPECT_TRUE(same(pts[first[ids[a]]], pts[a]));
    for (std::size_t b = 0; b < pts.size(); ++b) {
      EXPECT_EQ(ids[a] == ids[b], same(pts[a], pts[b])) << a << " " << b;
      if (less(pts[a], pts[b])) {
        EXPECT_LT(ids[a], ids[b]) << "ids in value order";
      }
    }
  }
  for (std::size_t w = 0; w < first.size(); ++w) EXPECT_EQ(ids[first[w]], w);
}

TEST(Weld, PointsMatchBruteForce) {
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const std::vector<glm::vec3> pts = random_points(200, seed);
    std::vector<std::uint32_t> ids, first;
    ASSERT_TRUE(weld_points(pts, ids, first));
    expect_weld_of(pts, ids, first);
  }
}

TEST(Weld, CornersMatchBruteForce) {
  const std::vector<glm::vec3> pts = random_points(64, 7);
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::uint32_t> pick(0, 63);
  std::vector<std::uint32_t> indices(300);
  for (std::uint32_t& i : indices) i = pick(rng);
  std::vector<glm::vec3> corners;
  for (const std::uint32_t i : indices) corners.push_back(pts[i]);
  std::vector<std::uint32_t> ids, first;
  ASSERT_TRUE(weld_corners(pts, indices, ids, first));
  expect_weld_of(corners, ids, first);
}

TEST(Weld, ZerosWeldAndNansWeldByBits) {
  const float nan_a = std::bit_cast<float>(0x7fc00001u), nan_b = std::bit_cast<float>(0x7fc00002u);
  const std::vector<glm::vec3> pts = {{0.0f, -0.0f, 1.0f},
                                      {-0.0f, 0.0f, 1.0f},
                                      {nan_a, 0.0f, 0.0f},
                                      {nan_a, 0.0f, 0.0f},
                                      {nan_b, 0.0f, 0.0f}};
  std::vector<std::uint32_t> ids, first;
  ASSERT_TRUE(weld_points(pts, ids, first));
  EXPECT_EQ(ids[0], ids[1]);
  EXPECT_EQ(ids[2], ids[3]);
  EXPECT_NE(ids[2], ids[4]);
  EXPECT_NE(ids[0], ids[2]);
  EXPECT_EQ(first.size(), 3u);
}

TEST(Weld, EmptyAndBadIndices) {
  std::vector<std::uint32_t> ids{1, 2}, first{3};
  ASSERT_TRUE(weld_points({}, ids, first));
  EXPECT_TRUE(ids.empty());
  EXPECT_TRUE(first.empty());
  const std::vector<glm::vec3> pts = {{0, 0, 0}, {1, 0, 0}};
  const std::vector<std::uint32_t> bad = {0, 1, 2};
  EXPECT_FALSE(weld_corners(pts, bad, ids, first));
  EXPECT_TRUE(ids.empty());
  EXPECT_TRUE(first.empty());
  const std::vector<std::uint32_t> huge = {std::numeric_limits<std::uint32_t>::max()};
  EXPECT_FALSE(weld_corners(pts, huge, ids, first));
}

}  // namespace
}  // namespace cullkit
