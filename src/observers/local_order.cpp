// Bond-orientational order psi_6 / psi_4 per disk and its time-averaged fractions (include/vibrodem/observers/local_order.hpp).
#include "vibrodem/observers/local_order.hpp"

#include <cmath>


namespace vibrodem {

void compute_local_order(const Snapshot& s, double cutoff, double hex_threshold,
                         double square_threshold, NeighborSearch& search, LocalOrder& out) {
  const std::size_t n = s.size();
  search.build(s, cutoff);
  out.psi6.resize(n);
  out.psi4.resize(n);
  out.neighbors.resize(n);
  out.order_class.resize(n);
  const auto& start = search.start();
  const auto& list = search.list();
  std::size_t hex = 0, square = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // exp(m i theta) = u^m for the unit bond u = (dx + i dz) / r, by repeated squaring.
    double re4 = 0.0, im4 = 0.0, re6 = 0.0, im6 = 0.0;
    for (std::int32_t e = start[i]; e < start[i + 1]; ++e) {
      const auto j = static_cast<std::size_t>(list[static_cast<std::size_t>(e)]);
      const double dx = s.x[j] - s.x[i], dz = s.z[j] - s.z[i];
      const double r = std::hypot(dx, dz);
      if (!(r > 0.0)) continue;
      const double c = dx / r, sn = dz / r;
      const double c2 = c * c - sn * sn, s2 = 2.0 * c * sn;     // u^2
      const double c4 = c2 * c2 - s2 * s2, s4 = 2.0 * c2 * s2;  // u^4
      re4 += c4;
      im4 += s4;
      re6 += c4 * c2 - s4 * s2;  // u^6 = u^4 u^2
      im6 += c4 * s2 + s4 * c2;
    }
    const std::int32_t m = start[i + 1] - start[i];
    out.neighbors[i] = m;
    const double inv = m > 0 ? 1.0 / m : 0.0;
    out.psi6[i] = std::hypot(re6, im6) * inv;
    out.psi4[i] = std::hypot(re4, im4) * inv;
    OrderClass k = OrderClass::kDisordered;
    if (out.psi6[i] > hex_threshold) {
      k = OrderClass::kHexagonal;
      ++hex;
    } else if (out.psi4[i] > square_threshold) {
      k = OrderClass::kSquare;
      ++square;
    }
    out.order_class[i] = k;
  }
  const double inv_n = n > 0 ? 1.0 / static_cast<double>(n) : 0.0;
  out.hexagonal_fraction = static_cast<double>(hex) * inv_n;
  out.square_fraction = static_cast<double>(square) * inv_n;
  out.disordered_fraction = n > 0 ? static_cast<double>(n - hex - square) * inv_n : 0.0;
}

LocalOrder compute_local_order(const Snapshot& s, double cutoff, double hex_threshold,
                               double square_threshold) {
  NeighborSearch search;
  LocalOrder out;
  compute_local_order(s, cutoff, hex_threshold, square_threshold, search, out);
  return out;
}

OrderObserver::OrderObserver(double cutoff, double hex_threshold, double square_threshold)
    : cutoff_(cutoff), hex_threshold_(hex_threshold), square_threshold_(square_threshold) {}

void OrderObserver::sample(const Snapshot& s, int, std::int64_t) {
  if (s.size() == 0) return;
  compute_local_order(s, cutoff_, hex_threshold_, square_threshold_, search_, order_);
  hex_sum_ += order_.hexagonal_fraction;
  square_sum_ += order_.square_fraction;
  disordered_sum_ += order_.disordered_fraction;
  ++count_;
  pending_ = true;
  pending_step_ = s.step;
  pending_time_ = s.time;
}

void OrderObserver::take_rows(std::vector<ObservableSample>& out) {
  if (pending_) {
    out.push_back({name_hex_, pending_step_, pending_time_, order_.hexagonal_fraction});
    out.push_back({name_square_, pending_step_, pending_time_, order_.square_fraction});
    out.push_back({name_disordered_, pending_step_, pending_time_, order_.disordered_fraction});
  }
  pending_ = false;
}

}  // namespace vibrodem
