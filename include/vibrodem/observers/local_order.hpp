// Local bond-orientational order psi_6 / psi_4 of each disk, and its fractions over a run.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vibrodem/observers/neighbor_search.hpp"
#include "vibrodem/observers/observable_rows.hpp"
#include "vibrodem/snapshot.hpp"

namespace vibrodem {

struct StateRecord;  // io/checkpoint.hpp

enum class OrderClass : std::uint8_t { kDisordered = 0, kHexagonal = 1, kSquare = 2 };

// For disk i with neighbours N_i (centres closer than cutoff) and theta_ij the angle
// of r_j - r_i from the x axis:
//   psi_6(i) = |(1/n_i) sum_{j in N_i} exp(6 i theta_ij)|,  psi_4(i) likewise with 4;
// 0 when n_i = 0. Class: hexagonal when psi_6 > hex_threshold, else square when
// psi_4 > square_threshold, else disordered.
struct LocalOrder {
  std::vector<double> psi6, psi4;          // moduli, index = original id
  std::vector<std::int32_t> neighbors;     // n_i
  std::vector<OrderClass> order_class;
  double hexagonal_fraction = 0.0, square_fraction = 0.0, disordered_fraction = 0.0;

  std::size_t size() const noexcept { return psi6.size(); }
};

LocalOrder compute_local_order(const Snapshot& s, double cutoff, double hex_threshold,
                               double square_threshold);
// Same into out, reusing search and out's buffers (no allocation once they have grown).
void compute_local_order(const Snapshot& s, double cutoff, double hex_threshold,
                         double square_threshold, NeighborSearch& search, LocalOrder& out);

// Fractions of hexagonal, square and disordered disks at every phase sample, averaged.
class OrderObserver {
 public:
  OrderObserver(double cutoff, double hex_threshold, double square_threshold);

  void sample(const Snapshot& s, int phase, std::int64_t cycle);
  // order/{hexagonal,square,disordered}_fraction of the samples since the last call.
  void take_rows(std::vector<ObservableSample>& out);

  std::int64_t samples() const noexcept { return count_; }
  double hexagonal_fraction() const noexcept { return mean(hex_sum_); }
  double square_fraction() const noexcept { return mean(square_sum_); }
  double disordered_fraction() const noexcept { return mean(disordered_sum_); }
  const LocalOrder& last() const noexcept { return order_; }
  // Checkpoint: every accumulator under keys prefix + "..." (src/observers/observer_state.cpp).
  void save_state(StateRecord& r, const std::string& prefix) const;
  void load_state(const StateRecord& r, const std::string& prefix);

 private:
  double mean(double sum) const noexcept { return count_ > 0 ? sum / static_cast<double>(count_) : 0.0; }

  double cutoff_, hex_threshold_, square_threshold_;
  NeighborSearch search_;
  LocalOrder order_;
  double hex_sum_ = 0.0, square_sum_ = 0.0, disordered_sum_ = 0.0;
  std::int64_t count_ = 0;
  bool pending_ = false;
  std::int64_t pending_step_ = 0;
  double pending_time_ = 0.0;
  std::string name_hex_ = "order/hexagonal_fraction", name_square_ = "order/square_fraction",
              name_disordered_ = "order/disordered_fraction";
};

}  // namespace vibrodem
