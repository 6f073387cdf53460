// Gear: the 5-value predictor-corrector of time.integrator = "gear4" (Nordsieck form, one force
// evaluation per step).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "vibrodem/engine/engine_state.hpp"
#include "vibrodem/particles.hpp"

namespace vibrodem {

// Each disk carries three Nordsieck columns of five values: for x and for z (a second-
// order equation, x'' = F/m) the value, the velocity and the scaled derivatives
// b_k = dt^k/k! d^k x/dt^k (k = 2..4); for the spin (a first-order equation, omega' = tau/I;
// no angle is needed) omega and s_k = dt^k/k! d^k omega/dt^k (k = 1..4). A step predicts
// N <- P N (P: the Pascal matrix of the Taylor series), evaluates the force once at the
// predicted state, and corrects N += c e with the misfit e of the highest derivative the
// equation fixes (b2 or s1) and Gear's coefficient vector c. ARCHITECTURE.md ("The Gear
// integrator") gives the coefficients and what they reach.
class Gear {
 public:
  // One row per value, one column per disk (rows contiguous, like the particle columns, so
  // the products run lane-parallel along the disks).
  using Nordsieck = Eigen::Matrix<double, 5, Eigen::Dynamic, Eigen::RowMajor>;
  // Evaluates the forces of the state in the particle columns at `time` (springs not
  // advanced); throws SimulationError on a fault.
  using Evaluate = std::function<void(double time)>;

  // The predictor matrices and corrector vectors of this time step.
  void configure(double dt);
  // Whether the columns follow the disks (false before the first step and after a change
  // in the number of disks).
  bool started(const Particles& p) const noexcept { return id_.size() == p.size(); }
  // b2 (and s1) from the forces, b3, b4 (s2, s3) from central differences of the force along
  // the Taylor trajectory at t -/+ dt, iterated twice: accurate to O(dt^2).
  void start(Particles& p, bool spin, double time, double dt, const Evaluate& evaluate);
  // The columns carried to the particles' slot order after a re-sort, by original id.
  void follow_storage_order(const Particles& p);
  // Predicted x, v, omega into the particle columns; returns the largest squared
  // displacement since the list build.
  double predict(Particles& p, bool spin, int threads);
  // Corrected from the forces in the particle columns (evaluated at the predicted state).
  void correct(Particles& p, bool spin, int threads);
  void save(StateRecord& r) const;
  void load(const StateRecord& r);

 private:
  template <class Fn>
  void by_blocks(std::size_t n, int threads, Fn&& fn);

  double dt_ = 0.0;
  Eigen::Matrix<double, 5, 5> predict_x_, predict_w_;  // P for (x, v, b2..b4), (omega, s1..s4)
  Eigen::Matrix<double, 5, 1> correct_x_, correct_w_;  // c
  Nordsieck x_, z_, w_, scratch_;
  Eigen::Matrix<double, 1, Eigen::Dynamic> misfit_;
  std::vector<std::int32_t> id_, slot_of_id_;
};

}  // namespace vibrodem
