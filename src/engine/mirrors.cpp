// Mirrors: copies between the particle columns and the interleaved records, as strided Eigen maps.
#include "vibrodem/engine/mirrors.hpp"

#include <Eigen/Core>

#include "vibrodem/engine/integrator.hpp"

namespace vibrodem {

namespace {

using Column = Eigen::Map<Eigen::ArrayXd>;
using ConstColumn = Eigen::Map<const Eigen::ArrayXd>;
// Member m of every record of `width` doubles, starting at record lo.
template <int kWidth>
using Field = Eigen::Map<Eigen::ArrayXd, 0, Eigen::InnerStride<kWidth>>;
template <int kWidth>
using ConstField = Eigen::Map<const Eigen::ArrayXd, 0, Eigen::InnerStride<kWidth>>;

}  // namespace

void Mirrors::resize(std::size_t n) {
  xz.assign(2 * n, 0.0);
  vw.assign(4 * n, 0.0);
}

void Mirrors::fill(const Particles& p, std::size_t lo, std::size_t hi, double predict) noexcept {
  if (hi <= lo) return;
  const auto n = static_cast<Eigen::Index>(hi - lo);
  Field<2>(xz.data() + 2 * lo, n) = ConstColumn(p.x.data() + lo, n);
  Field<2>(xz.data() + 2 * lo + 1, n) = ConstColumn(p.z.data() + lo, n);
  Field<4>(vw.data() + 4 * lo + 3, n) = ConstColumn(p.radius.data() + lo, n);
  if (predict > 0.0) {
    // A plain loop with the disk pass's expression (kicked), so the bits are the same.
    for (std::size_t i = lo; i < hi; ++i) {
      vw[4 * i] = kicked(p.vx[i], p.fx[i], p.inv_mass[i], predict);
      vw[4 * i + 1] = kicked(p.vz[i], p.fz[i], p.inv_mass[i], predict);
      vw[4 * i + 2] = kicked(p.omega[i], p.torque[i], p.inv_inertia[i], predict);
    }
    return;
  }
  Field<4>(vw.data() + 4 * lo, n) = ConstColumn(p.vx.data() + lo, n);
  Field<4>(vw.data() + 4 * lo + 1, n) = ConstColumn(p.vz.data() + lo, n);
  Field<4>(vw.data() + 4 * lo + 2, n) = ConstColumn(p.omega.data() + lo, n);
}

void Mirrors::store(Particles& p, std::size_t lo, std::size_t hi, bool velocities) const noexcept {
  if (hi <= lo) return;
  const auto n = static_cast<Eigen::Index>(hi - lo);
  Column(p.x.data() + lo, n) = ConstField<2>(xz.data() + 2 * lo, n);
  Column(p.z.data() + lo, n) = ConstField<2>(xz.data() + 2 * lo + 1, n);
  if (!velocities) return;
  Column(p.vx.data() + lo, n) = ConstField<4>(vw.data() + 4 * lo, n);
  Column(p.vz.data() + lo, n) = ConstField<4>(vw.data() + 4 * lo + 1, n);
  Column(p.omega.data() + lo, n) = ConstField<4>(vw.data() + 4 * lo + 2, n);
}

}  // namespace vibrodem
