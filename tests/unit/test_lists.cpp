// CellList and NeighborList against a brute-force O(N^2) oracle (cell_list.hpp, neighbor_list.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "vibrodem/cell_list.hpp"
#include "vibrodem/neighbor_list.hpp"

namespace vibrodem {
namespace {

struct Cloud {
  std::vector<double> x, z, r;
  void add(double px, double pz, double radius) {
    x.push_back(px);
    z.push_back(pz);
    r.push_back(radius);
  }
  std::size_t size() const { return x.size(); }
  double r_max() const { return *std::max_element(r.begin(), r.end()); }
};

using PairSet = std::set<std::pair<std::int32_t, std::int32_t>>;

// The oracle: every slot pair i < j with |r_i - r_j| < R_i + R_j + skin, evaluated with
// the same arithmetic as the list (squared distance against squared cutoff).
PairSet brute_force(const Cloud& c, double skin) {
  PairSet out;
  for (std::size_t i = 0; i < c.size(); ++i)
    for (std::size_t j = i + 1; j < c.size(); ++j) {
      const double rx = c.x[i] - c.x[j], rz = c.z[i] - c.z[j];
      const double cut = c.r[i] + c.r[j] + skin;
      if (rx * rx + rz * rz < cut * cut)
        out.emplace(static_cast<std::int32_t>(i), static_cast<std::int32_t>(j));
    }
  return out;
}

// Grid over the simulation box [-10, 10] x [-50, 50] as Simulation configures it.
void configure(CellList& cells, const Cloud& c, double skin) {
  cells.configure(-10.0, 10.0, -50.0, 50.0, 2.0 * c.r_max() + skin);
}

// Cell list invariants: cell size >= min_cell, order is a permutation, each cell's
// run holds exactly its disks in increasing slot order (stable counting sort).
void check_cells(const CellList& cells, const Cloud& c, double min_cell) {
  ASSERT_GE(cells.nx(), 1);
  ASSERT_GE(cells.nz(), 1);
  EXPECT_GE(20.0 / cells.nx(), min_cell);
  EXPECT_GE(100.0 / cells.nz(), min_cell);
  const auto& start = cells.cell_start();
  const auto& order = cells.order();
  const auto& cell = cells.cell_index();
  ASSERT_EQ(start.size(), static_cast<std::size_t>(cells.nx()) * cells.nz() + 1);
  ASSERT_EQ(order.size(), c.size());
  ASSERT_EQ(cell.size(), c.size());
  EXPECT_EQ(start.front(), 0);
  EXPECT_EQ(static_cast<std::size_t>(start.back()), c.size());
  std::vector<int> seen(c.size(), 0);
  for (std::size_t cc = 0; cc + 1 < start.size(); ++cc) {
    ASSERT_LE(start[cc], start[cc + 1]);
    for (std::int32_t k = start[cc]; k < start[cc + 1]; ++k) {
      const std::int32_t i = order[static_cast<std::size_t>(k)];
      ASSERT_GE(i, 0);
      ASSERT_LT(static_cast<std::size_t>(i), c.size());
      ++seen[static_cast<std::size_t>(i)];
      EXPECT_EQ(cell[static_cast<std::size_t>(i)], static_cast<std::int32_t>(cc));
      EXPECT_EQ(cells.cell_of(c.x[static_cast<std::size_t>(i)], c.z[static_cast<std::size_t>(i)]),
                static_cast<int>(cc));
      if (k > start[cc]) {
        EXPECT_LT(order[static_cast<std::size_t>(k - 1)], i) << "not stable in cell " << cc;
      }
    }
  }
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(seen[i], 1) << "slot " << i;
}

// The half list equals the oracle exactly (no pair missing, none extra, none twice,
// first < second); the full list has each pair exactly twice, once in the row of
// each of its disks, with the same pair index.
void check_against_oracle(const Cloud& c, double skin, const char* what) {
  SCOPED_TRACE(what);
  CellList cells;
  configure(cells, c, skin);
  NeighborList list;
  list.build(c.x.data(), c.z.data(), c.r.data(), c.size(), skin, cells);
  check_cells(cells, c, 2.0 * c.r_max() + skin);

  const PairSet oracle = brute_force(c, skin);
  const auto& first = list.first();
  const auto& second = list.second();
  ASSERT_EQ(first.size(), list.pair_count());
  ASSERT_EQ(second.size(), list.pair_count());
  PairSet got;
  for (std::size_t p = 0; p < list.pair_count(); ++p) {
    EXPECT_LT(first[p], second[p]) << "pair " << p;
    EXPECT_TRUE(got.emplace(first[p], second[p]).second) << "pair (" << first[p] << ", " << second[p] << ") twice";
  }
  std::vector<std::pair<std::int32_t, std::int32_t>> missing, extra;
  std::set_difference(oracle.begin(), oracle.end(), got.begin(), got.end(), std::back_inserter(missing));
  std::set_difference(got.begin(), got.end(), oracle.begin(), oracle.end(), std::back_inserter(extra));
  EXPECT_TRUE(missing.empty()) << missing.size() << " pairs missing, e.g. (" << missing.front().first << ", "
                               << missing.front().second << ")";
  EXPECT_TRUE(extra.empty()) << extra.size() << " extra pairs, e.g. (" << extra.front().first << ", "
                             << extra.front().second << ")";
  EXPECT_EQ(got.size(), oracle.size());

  const auto& row = list.row_start();
  const auto& partner = list.partner();
  const auto& pair = list.pair_of_entry();
  ASSERT_EQ(row.size(), c.size() + 1);
  ASSERT_EQ(partner.size(), 2 * list.pair_count());
  ASSERT_EQ(pair.size(), 2 * list.pair_count());
  EXPECT_EQ(row.front(), 0);
  EXPECT_EQ(static_cast<std::size_t>(row.back()), 2 * list.pair_count());
  std::vector<int> in_first_row(list.pair_count(), 0), in_second_row(list.pair_count(), 0);
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_LE(row[i], row[i + 1]);
    std::set<std::int32_t> partners;
    for (std::int32_t e = row[i]; e < row[i + 1]; ++e) {
      const auto pe = static_cast<std::size_t>(pair[static_cast<std::size_t>(e)]);
      const std::int32_t j = partner[static_cast<std::size_t>(e)];
      ASSERT_LT(pe, list.pair_count());
      EXPECT_TRUE(partners.insert(j).second) << "partner " << j << " twice in row " << i;
      const auto si = static_cast<std::int32_t>(i);
      if (first[pe] == si && second[pe] == j) {
        ++in_first_row[pe];
      } else if (second[pe] == si && first[pe] == j) {
        ++in_second_row[pe];
      } else {
        ADD_FAILURE() << "row " << i << " entry " << e << ": partner " << j << " with pair " << pe << " = ("
                      << first[pe] << ", " << second[pe] << ")";
      }
    }
  }
  for (std::size_t p = 0; p < list.pair_count(); ++p) {
    EXPECT_EQ(in_first_row[p], 1) << "pair " << p;
    EXPECT_EQ(in_second_row[p], 1) << "pair " << p;
  }
}

TEST(NeighborList, UniformRandomWithOverlaps) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> ux(-10.0, 10.0), uz(-50.0, 50.0);
  Cloud c;
  for (int i = 0; i < 1500; ++i) c.add(ux(rng), uz(rng), 0.5);
  // A dense blob where disks overlap freely.
  std::uniform_real_distribution<double> bx(-2.0, 2.0), bz(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) c.add(bx(rng), bz(rng), 0.5);
  for (double skin : {0.0, 0.2, 0.7}) check_against_oracle(c, skin, "uniform random");
}

TEST(NeighborList, DenseHexagonalPacking) {
  // Close-packed rows with spacing a slightly below the diameter (every neighbour overlaps).
  Cloud c;
  const double a = 0.999;
  for (int row = 0; row < 100; ++row) {
    const double z = -49.5 + row * a * std::sqrt(3.0) / 2.0;
    const double shift = (row % 2) ? 0.5 * a : 0.0;
    for (int col = 0; col < 19; ++col) c.add(-9.5 + shift + col * a, z, 0.5);
  }
  check_against_oracle(c, 0.2, "hexagonal, a = 0.999");
  // Every interior disk has its six neighbours within d + skin and none beyond sqrt(3) a.
  CellList cells;
  configure(cells, c, 0.2);
  NeighborList list;
  list.build(c.x.data(), c.z.data(), c.r.data(), c.size(), 0.2, cells);
  const std::size_t interior = 50 * 19 + 9;
  EXPECT_EQ(list.row_start()[interior + 1] - list.row_start()[interior], 6);
}

TEST(NeighborList, Polydisperse) {
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> ux(-10.0, 10.0), uz(-50.0, 50.0), ud(0.5, 1.5);
  Cloud c;
  for (int i = 0; i < 1200; ++i) c.add(ux(rng), uz(rng), 0.5 * ud(rng));
  // Make sure the extremes are present: the biggest next to the smallest.
  c.add(0.0, 0.0, 0.75);
  c.add(1.05, 0.0, 0.25);
  c.add(0.0, 1.55, 0.75);
  for (double skin : {0.1, 0.3}) check_against_oracle(c, skin, "polydisperse 0.5..1.5");
}

TEST(NeighborList, DisksOnCellBoundaries) {
  // R = 0.5 and skin 0.25 make cells of exactly 1.25 (16 x 80 on [-10, 10] x [-50, 50]).
  // (a) disks on every other cell corner, 1.25 apart: the distance equals the cutoff
  //     R_i + R_j + skin = 1.25, which is not a pair (strict <): no pairs at all.
  // (b) disks on every cell boundary and half-way between, 0.625 apart: pairs at 0.625
  //     and along the diagonals (0.884), none at 1.25; the disks of the grid's last
  //     boundary (x = 10, z = 50) lie on its upper edge.
  const double skin = 0.25;
  Cloud corners;
  for (int i = 0; i <= 16; ++i)
    for (int k = 0; k <= 80; k += 2) corners.add(-10.0 + 1.25 * i, -50.0 + 1.25 * k, 0.5);
  for (int i = 0; i <= 16; i += 2)
    for (int k = 1; k <= 80; k += 2) corners.add(-10.0 + 1.25 * i, -50.0 + 1.25 * k, 0.5);
  EXPECT_TRUE(brute_force(corners, skin).empty());
  check_against_oracle(corners, skin, "cell corners, distance = cutoff");

  Cloud lattice;
  for (int i = 0; i <= 32; ++i)
    for (int k = 0; k <= 160; ++k) lattice.add(-10.0 + 0.625 * i, -50.0 + 0.625 * k, 0.5);
  check_against_oracle(lattice, skin, "lattice of half cells");
  // Interior disk: 4 axial + 4 diagonal neighbours within 1.25.
  const PairSet all = brute_force(lattice, skin);
  const std::size_t interior = 16 * 161 + 80;
  std::size_t degree = 0;
  for (const auto& pr : all)
    if (static_cast<std::size_t>(pr.first) == interior || static_cast<std::size_t>(pr.second) == interior) ++degree;
  EXPECT_EQ(degree, 8u);
  CellList cells;
  configure(cells, lattice, skin);
  EXPECT_EQ(cells.nx(), 16);
  EXPECT_EQ(cells.nz(), 80);
}

TEST(NeighborList, DisksOutsideTheGrid) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Cloud c;
  // Inside, near each edge.
  for (int i = 0; i < 100; ++i) c.add(-9.8 + 0.2 * u(rng), 10.0 * u(rng), 0.5);
  for (int i = 0; i < 100; ++i) c.add(9.8 + 0.2 * u(rng), 10.0 * u(rng), 0.5);
  for (int i = 0; i < 100; ++i) c.add(5.0 * u(rng), -49.8 + 0.2 * u(rng), 0.5);
  // Just outside each edge (an escaped disk must still see its neighbours) ...
  for (int i = 0; i < 50; ++i) c.add(-10.5 + 0.4 * u(rng), 10.0 * u(rng), 0.5);
  for (int i = 0; i < 50; ++i) c.add(10.5 + 0.4 * u(rng), 10.0 * u(rng), 0.5);
  for (int i = 0; i < 50; ++i) c.add(5.0 * u(rng), -50.5 + 0.4 * u(rng), 0.5);
  for (int i = 0; i < 50; ++i) c.add(5.0 * u(rng), 50.5 + 0.4 * u(rng), 0.5);
  // ... far outside, in clusters that overlap each other, and beyond the corners.
  for (int i = 0; i < 30; ++i) c.add(-40.0 + u(rng), 3.0 * u(rng), 0.5);
  for (int i = 0; i < 30; ++i) c.add(30.0 + u(rng), 200.0 + u(rng), 0.5);
  for (int i = 0; i < 30; ++i) c.add(-12.0 + u(rng), -52.0 + u(rng), 0.5);
  check_against_oracle(c, 0.2, "out of grid");

  CellList cells;
  configure(cells, c, 0.2);
  // Out-of-grid disks go to the nearest edge cell.
  EXPECT_EQ(cells.cell_of(-40.0, -50.0 + 1e-9), 0);
  EXPECT_EQ(cells.cell_of(40.0, -60.0), cells.nx() - 1);
  EXPECT_EQ(cells.cell_of(-40.0, 500.0), (cells.nz() - 1) * cells.nx());
  EXPECT_EQ(cells.cell_of(1e300, 1e300), cells.nx() * cells.nz() - 1);
  const int nan_cell = cells.cell_of(std::nan(""), std::nan(""));
  EXPECT_GE(nan_cell, 0);
  EXPECT_LT(nan_cell, cells.nx() * cells.nz());
}

TEST(NeighborList, RebuildReusesObjects) {
  // A second build with other positions must not keep pairs of the first.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(-10.0, 10.0), uz(-50.0, 50.0);
  Cloud a, b;
  for (int i = 0; i < 800; ++i) a.add(ux(rng), uz(rng), 0.5);
  for (int i = 0; i < 300; ++i) b.add(ux(rng), 0.2 * uz(rng), 0.5);
  CellList cells;
  configure(cells, a, 0.2);
  NeighborList list;
  list.build(a.x.data(), a.z.data(), a.r.data(), a.size(), 0.2, cells);
  list.build(b.x.data(), b.z.data(), b.r.data(), b.size(), 0.2, cells);
  PairSet got;
  for (std::size_t p = 0; p < list.pair_count(); ++p) got.emplace(list.first()[p], list.second()[p]);
  EXPECT_EQ(got, brute_force(b, 0.2));
  EXPECT_EQ(list.row_start().size(), b.size() + 1);
  check_cells(cells, b, 1.2);
}

TEST(NeighborList, EmptyAndSingle) {
  CellList cells;
  cells.configure(-10.0, 10.0, -50.0, 50.0, 1.2);
  NeighborList list;
  list.build(nullptr, nullptr, nullptr, 0, 0.2, cells);
  EXPECT_EQ(list.pair_count(), 0u);
  ASSERT_EQ(list.row_start().size(), 1u);
  const double x = 0.0, z = 0.0, r = 0.5;
  list.build(&x, &z, &r, 1, 0.2, cells);
  EXPECT_EQ(list.pair_count(), 0u);
  EXPECT_EQ(list.row_start().size(), 2u);
}

}  // namespace
}  // namespace vibrodem
