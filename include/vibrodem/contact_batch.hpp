// ContactBatch: the touching pairs of one band in one time step, gathered into contiguous
// columns so that the contact law runs lane-parallel without indexed loads
// (src/pair_gather.hpp fills it; the pair pass, src/engine/pair_pass.cpp, evaluates and
// scatters it).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace vibrodem {

struct ContactBatch {
  // The batch is padded to whole vectors of this many pairs with copies of its last pair.
  static constexpr std::size_t kLanes = 8;

  std::vector<std::uint8_t> touch;  // per pair of the band: 1 where it touches (portable path)
  std::vector<std::int32_t> pair, first, second;  // list index and the two disks' slots
  std::vector<double> rx, rz;                     // r_a - r_c
  // |r_a - r_c| and its reciprocal, the first loop of stage 2 (src/engine/pair_pass.cpp).
  std::vector<double> dist, inv_dist;
  std::vector<double> d, m_eff, r_a, r_c;
  std::vector<double> spring;    // tangential spring valid for this step (else 0)
  std::vector<double> dvx, dvz;  // v_a - v_c
  std::vector<double> spin;      // R_a w_a + R_c w_c
  // Results: force on the first disk (x, z), torques R_a f_t and R_c f_t (the one-size
  // kernels leave tc unwritten: it equals ta), new spring, and the overlap where it breaks
  // safety.max_overlap (else 0).
  std::vector<double> px, pz, ta, tc, spring_new, overlap;
  // 1 where the contact has an event of contact.onset = "touch" in this step (it starts or
  // ends, or its Coulomb cone closes): stage 2 evaluates those once more with the event
  // rules (src/engine/pair_pass.cpp). As wide as a double: a narrower column would make
  // the compiler vectorise the contact law 64 (bytes) contacts at a time, spilling.
  std::vector<std::int64_t> event;
  std::vector<std::int32_t> event_list;  // the marked contacts, in order (stage 2)
  // With AVX-512 or AVX2, from stage 1 for the springs' stores: the band's groups of eight pairs
  // that hold a touching pair, in order, each as 256 g + the mask of its touching pairs (bit l:
  // pair 8 g + l), and how many there are.
  std::vector<std::int32_t> touch_group;
  std::size_t touch_groups = 0;
  // The result columns as plain pointers: T = double to write them (stage 2), const double
  // to read them (stage 3).
  template <class T>
  struct Results {
    T* px;
    T* pz;
    T* ta;
    T* tc;
    T* spring_new;
    T* overlap;
  };
  Results<double> results() noexcept {
    return {px.data(), pz.data(), ta.data(), tc.data(), spring_new.data(), overlap.data()};
  }
  Results<const double> results() const noexcept {
    return {px.data(), pz.data(), ta.data(), tc.data(), spring_new.data(), overlap.data()};
  }
  // The disk pass's list of the disks marked near a wall (one entry per disk, plus one).
  std::vector<std::int32_t> near_wall;

  // Room for a band of up to `pairs` pairs (the vector stores may write a whole vector
  // past the last pair).
  void reserve(std::size_t pairs) {
    for (auto* v : int_columns()) v->reserve(pairs + 2 * kLanes);
    for (auto* v : double_columns()) v->reserve(pairs + 2 * kLanes);
    touch.reserve(pairs + 2 * kLanes);
    event.reserve(pairs + 2 * kLanes);
    touch_group.reserve(pairs / kLanes + 2);
  }
  void resize(std::size_t pairs) {
    for (auto* v : int_columns()) v->resize(pairs + 2 * kLanes);
    for (auto* v : double_columns()) v->resize(pairs + 2 * kLanes);
    touch.resize(pairs + 2 * kLanes);
    event.resize(pairs + 2 * kLanes);
    touch_group.resize(pairs / kLanes + 2);
  }
  std::size_t bytes() const noexcept {
    return touch.capacity() + touch_group.capacity() * sizeof(std::int32_t) +
           event.capacity() * sizeof(std::int64_t) +
           (pair.capacity() * 4 + near_wall.capacity()) * sizeof(std::int32_t) +
           rx.capacity() * 18 * sizeof(double);
  }

 private:
  std::array<std::vector<std::int32_t>*, 4> int_columns() {
    return {&pair, &first, &second, &event_list};
  }
  std::array<std::vector<double>*, 18> double_columns() {
    return {&rx, &rz, &dist, &inv_dist, &d,  &m_eff, &r_a,        &r_c,    &spring,
            &dvx, &dvz, &spin, &px,      &pz, &ta,    &tc,  &spring_new, &overlap};
  }
};

}  // namespace vibrodem
