// Gear: start-up of the Nordsieck columns, predictor (Pascal matrix) and corrector (coefficient
// vector) as Eigen products.
#include "vibrodem/engine/gear.hpp"

#include <omp.h>

#include <algorithm>
#include <string>

namespace vibrodem {

namespace {

using Row = Eigen::Map<Eigen::RowVectorXd>;
using ConstRow = Eigen::Map<const Eigen::RowVectorXd>;

template <class A>
Row row_of(std::vector<double, A>& c) {
  return Row(c.data(), static_cast<Eigen::Index>(c.size()));
}
template <class A>
ConstRow row_of(const std::vector<double, A>& c) {
  return ConstRow(c.data(), static_cast<Eigen::Index>(c.size()));
}

// The accelerations and their first two time derivatives along the Taylor trajectory, from
// central differences of the force at t -/+ eps (eps = dt), iterated twice.
struct Derivatives {
  Particles::Reals ax, az, al;  // x'', z'', omega'
  Particles::Reals jx, jz, qx, qz, d1, d2;
};

Derivatives differentiate(Particles& p, bool spin, double t, double eps,
                          const Gear::Evaluate& evaluate) {
  const std::size_t n = p.size();
  Derivatives d;
  const Particles::Reals x = p.x, z = p.z, vx = p.vx, vz = p.vz, om = p.omega;
  evaluate(t);
  for (auto* c : {&d.ax, &d.az, &d.al}) c->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    d.ax[i] = p.fx[i] * p.inv_mass[i];
    d.az[i] = p.fz[i] * p.inv_mass[i];
    d.al[i] = spin ? p.torque[i] * p.inv_inertia[i] : 0.0;
  }
  for (auto* c : {&d.jx, &d.jz, &d.qx, &d.qz, &d.d1, &d.d2}) c->assign(n, 0.0);
  Particles::Reals fx[2], fz[2], tq[2];
  const auto restore = [&] {
    p.x = x;
    p.z = z;
    p.vx = vx;
    p.vz = vz;
    p.omega = om;
  };
  try {
    for (int iteration = 0; iteration < 2; ++iteration) {
      for (int side = 0; side < 2; ++side) {
        const double h = side ? eps : -eps, h2 = h * h / 2, h3 = h2 * h / 3, h4 = h3 * h / 4;
        for (std::size_t i = 0; i < n; ++i) {
          p.x[i] = x[i] + h * vx[i] + h2 * d.ax[i] + h3 * d.jx[i] + h4 * d.qx[i];
          p.z[i] = z[i] + h * vz[i] + h2 * d.az[i] + h3 * d.jz[i] + h4 * d.qz[i];
          p.vx[i] = vx[i] + h * d.ax[i] + h2 * d.jx[i] + h3 * d.qx[i];
          p.vz[i] = vz[i] + h * d.az[i] + h2 * d.jz[i] + h3 * d.qz[i];
          p.omega[i] = om[i] + h * d.al[i] + h2 * d.d1[i] + h3 * d.d2[i];
        }
        evaluate(t + h);
        fx[side] = p.fx;
        fz[side] = p.fz;
        tq[side] = p.torque;
      }
      for (std::size_t i = 0; i < n; ++i) {
        const double im = p.inv_mass[i], ii = spin ? p.inv_inertia[i] : 0.0;
        d.jx[i] = (fx[1][i] - fx[0][i]) * im / (2 * eps);
        d.jz[i] = (fz[1][i] - fz[0][i]) * im / (2 * eps);
        d.qx[i] = (fx[1][i] * im - 2 * d.ax[i] + fx[0][i] * im) / (eps * eps);
        d.qz[i] = (fz[1][i] * im - 2 * d.az[i] + fz[0][i] * im) / (eps * eps);
        d.d1[i] = (tq[1][i] - tq[0][i]) * ii / (2 * eps);
        d.d2[i] = (tq[1][i] * ii - 2 * d.al[i] + tq[0][i] * ii) / (eps * eps);
      }
    }
  } catch (...) {
    restore();
    evaluate(t);
    throw;
  }
  restore();
  evaluate(t);  // the forces of the state itself, as before
  return d;
}

}  // namespace

// Predictor: the Pascal matrix P_jk = C(k, j) on the scaled values (x, dt v, b2, b3, b4),
// written here for (x, v, b2, b3, b4): row 0 takes dt, row 1 is divided by dt. Corrector:
// Gear's coefficients for a second-order equation (19/120, 3/4, 1, 1/2, 1/12; the second
// divided by dt for v) and for a first-order one (251/720, 1, 11/12, 1/3, 1/24).
void Gear::configure(double dt) {
  dt_ = dt;
  predict_w_ << 1, 1, 1, 1, 1,  //
      0, 1, 2, 3, 4,            //
      0, 0, 1, 3, 6,            //
      0, 0, 0, 1, 4,            //
      0, 0, 0, 0, 1;
  predict_x_ = predict_w_;
  predict_x_(0, 1) = dt;
  predict_x_.row(1) /= dt;
  predict_x_(1, 1) = 1.0;
  correct_x_ << 19.0 / 120.0, 3.0 / 4.0 / dt, 1.0, 1.0 / 2.0, 1.0 / 12.0;
  correct_w_ << 251.0 / 720.0, 1.0, 11.0 / 12.0, 1.0 / 3.0, 1.0 / 24.0;
}

// Started with b3, b4 zero instead, the Nordsieck vector relaxes over a few steps and the
// global error falls to second order (tests/unit/test_integrators.cpp). The trial
// evaluations do not advance the tangential springs, so their part of the jerk is
// approximate.
void Gear::start(Particles& p, bool spin, double time, double dt, const Evaluate& evaluate) {
  const auto n = static_cast<Eigen::Index>(p.size());
  const Derivatives d = differentiate(p, spin, time, dt, evaluate);
  const double c2 = dt * dt / 2, c3 = c2 * dt / 3, c4 = c3 * dt / 4;
  for (Nordsieck* m : {&x_, &z_, &w_, &scratch_}) m->setZero(5, n);
  misfit_.setZero(n);
  const double scale[3] = {c2, c3, c4};
  const Particles::Reals* of_x[3] = {&d.ax, &d.jx, &d.qx};
  const Particles::Reals* of_z[3] = {&d.az, &d.jz, &d.qz};
  const Particles::Reals* of_w[3] = {&d.al, &d.d1, &d.d2};
  for (int k = 0; k < 3; ++k) {
    x_.row(k + 2) = scale[k] * row_of(*of_x[k]);
    z_.row(k + 2) = scale[k] * row_of(*of_z[k]);
    if (spin) w_.row(k + 1) = (k == 0 ? dt : scale[k - 1]) * row_of(*of_w[k]);
  }
  id_ = p.id;
}

void Gear::follow_storage_order(const Particles& p) {
  if (id_ == p.id) return;
  const std::size_t n = p.size();
  slot_of_id_.resize(n);
  for (std::size_t k = 0; k < n; ++k)
    slot_of_id_[static_cast<std::size_t>(id_[k])] = static_cast<std::int32_t>(k);
  for (Nordsieck* m : {&x_, &z_, &w_}) {
    for (std::size_t k = 0; k < n; ++k)
      scratch_.col(static_cast<Eigen::Index>(k)) =
          m->col(slot_of_id_[static_cast<std::size_t>(p.id[k])]);
    m->swap(scratch_);
  }
  id_ = p.id;
}

// fn(first column, columns) over the disks cut into one block per thread: every column is
// computed alone, so the bits do not depend on the threads.
template <class Fn>
void Gear::by_blocks(std::size_t n, int threads, Fn&& fn) {
  const auto total = static_cast<Eigen::Index>(n);
  if (threads <= 1) {
    fn(Eigen::Index{0}, total);
    return;
  }
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int b = 0; b < threads; ++b) {
    const Eigen::Index lo = total * b / threads, hi = total * (b + 1) / threads;
    fn(lo, hi - lo);
  }
}

double Gear::predict(Particles& p, bool spin, int threads) {
  const std::size_t n = p.size();
  x_.row(0) = row_of(p.x);
  x_.row(1) = row_of(p.vx);
  z_.row(0) = row_of(p.z);
  z_.row(1) = row_of(p.vz);
  w_.row(0) = row_of(p.omega);
  // N <- P N, through the scratch columns (a block of N is read whole before it is written).
  by_blocks(n, threads, [&](Eigen::Index lo, Eigen::Index len) {
    const auto advance = [&](Nordsieck& m, const Eigen::Matrix<double, 5, 5>& pascal) {
      auto block = m.middleCols(lo, len);
      auto tmp = scratch_.middleCols(lo, len);
      tmp.noalias() = pascal.lazyProduct(block);
      block = tmp;
    };
    advance(x_, predict_x_);
    advance(z_, predict_x_);
    if (spin) advance(w_, predict_w_);
  });
  row_of(p.x) = x_.row(0);
  row_of(p.vx) = x_.row(1);
  row_of(p.z) = z_.row(0);
  row_of(p.vz) = z_.row(1);
  if (spin) row_of(p.omega) = w_.row(0);
  double worst = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = p.x[i] - p.x0[i], dz = p.z[i] - p.z0[i];
    worst = std::max(worst, dx * dx + dz * dz);
  }
  return worst;
}

// The misfit e of the highest derivative each equation fixes, dt^2/2 F/m - b2 (translation)
// and dt tau/I - s1 (spin), corrects every value: N += c e.
void Gear::correct(Particles& p, bool spin, int threads) {
  const double h2 = 0.5 * dt_ * dt_;
  by_blocks(p.size(), threads, [&](Eigen::Index lo, Eigen::Index len) {
    const auto column = [&](const Particles::Reals& c) {
      return ConstRow(c.data() + lo, len).array();
    };
    auto e = misfit_.middleCols(lo, len);
    e = (h2 * column(p.fx) * column(p.inv_mass) - x_.row(2).segment(lo, len).array()).matrix();
    x_.middleCols(lo, len).noalias() += correct_x_ * e;
    e = (h2 * column(p.fz) * column(p.inv_mass) - z_.row(2).segment(lo, len).array()).matrix();
    z_.middleCols(lo, len).noalias() += correct_x_ * e;
    if (spin) {
      e = (dt_ * column(p.torque) * column(p.inv_inertia) - w_.row(1).segment(lo, len).array())
              .matrix();
      w_.middleCols(lo, len).noalias() += correct_w_ * e;
    }
  });
  row_of(p.x) = x_.row(0);
  row_of(p.vx) = x_.row(1);
  row_of(p.z) = z_.row(0);
  row_of(p.vz) = z_.row(1);
  if (spin) row_of(p.omega) = w_.row(0);
}

// Checkpoint keys: bx0..bx2 and bz0..bz2 the rows b2..b4, s0..s3 the rows s1..s4, id the
// slot order they are stored in.
void Gear::save(StateRecord& r) const {
  const auto put = [&](const std::string& key, const Nordsieck& m, Eigen::Index row) {
    std::vector<double> v(static_cast<std::size_t>(m.cols()));
    row_of(v) = m.row(row);
    r.put_reals(key, v);
  };
  r.put_int("gear4", 1);
  for (int k = 0; k < 3; ++k) {
    put("bx" + std::to_string(k), x_, k + 2);
    put("bz" + std::to_string(k), z_, k + 2);
  }
  for (int k = 0; k < 4; ++k) put("s" + std::to_string(k), w_, k + 1);
  r.put_ints("id", id_);
}

void Gear::load(const StateRecord& r) {
  r.int_array("id", id_);
  const auto n = static_cast<Eigen::Index>(id_.size());
  for (Nordsieck* m : {&x_, &z_, &w_, &scratch_}) m->setZero(5, n);
  misfit_.setZero(n);
  const auto get = [&](const std::string& key, Nordsieck& m, Eigen::Index row) {
    const std::vector<double>& v = r.real_array(key);
    if (static_cast<Eigen::Index>(v.size()) != n)
      throw CheckpointError("state value " + key + " has " + std::to_string(v.size()) +
                            " entries, expected " + std::to_string(n));
    m.row(row) = row_of(v);
  };
  for (int k = 0; k < 3; ++k) {
    get("bx" + std::to_string(k), x_, k + 2);
    get("bz" + std::to_string(k), z_, k + 2);
  }
  for (int k = 0; k < 4; ++k) get("s" + std::to_string(k), w_, k + 1);
}

}  // namespace vibrodem
