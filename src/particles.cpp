// Particles: column storage, growth at setup and permutation by cell order.
#include "vibrodem/particles.hpp"

namespace vibrodem {

namespace {
template <class T, class A, class S>
void apply(std::vector<T, A>& col, const std::vector<std::int32_t>& order,
           std::vector<S>& scratch) {
  scratch.resize(col.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = col[static_cast<std::size_t>(order[k])];
  for (std::size_t k = 0; k < order.size(); ++k) col[k] = scratch[k];
}
}  // namespace

void Particles::resize(std::size_t n) {
  for (auto* c : {&x, &z, &vx, &vz, &omega, &fx, &fz, &torque, &radius, &mass, &inv_mass, &inv_inertia,
                  &x0, &z0, &wall_xi[0], &wall_xi[1], &wall_xi[2], &wall_xi[3]})
    c->resize(n, 0.0);
  id.resize(n, 0);
  flags.resize(n, 0);
}

void Particles::push_back(double px, double pz, double pvx, double pvz, double pomega,
                          double diameter, double mass, std::uint8_t flag) {
  const std::size_t n = size();
  resize(n + 1);
  x[n] = px;
  z[n] = pz;
  vx[n] = pvx;
  vz[n] = pvz;
  omega[n] = pomega;
  radius[n] = 0.5 * diameter;
  this->mass[n] = mass;
  inv_mass[n] = 1.0 / mass;
  inv_inertia[n] = 8.0 / (mass * diameter * diameter);  // I = m sigma^2 / 8
  id[n] = static_cast<std::int32_t>(n);
  flags[n] = flag;
}

void Particles::permute(const std::vector<std::int32_t>& order, std::vector<double>& scratch_d,
                        std::vector<std::int32_t>& scratch_i,
                        std::vector<std::uint8_t>& scratch_u8) {
  for (auto* c : {&x, &z, &vx, &vz, &omega, &fx, &fz, &torque, &radius, &mass, &inv_mass, &inv_inertia,
                  &x0, &z0, &wall_xi[0], &wall_xi[1], &wall_xi[2], &wall_xi[3]})
    apply(*c, order, scratch_d);
  apply(id, order, scratch_i);
  apply(flags, order, scratch_u8);
}

void Particles::slots_by_id(std::vector<std::int32_t>& slot) const {
  slot.resize(size());
  for (std::size_t k = 0; k < size(); ++k) slot[static_cast<std::size_t>(id[k])] = static_cast<std::int32_t>(k);
}

std::size_t Particles::bytes() const noexcept {
  return size() * (18 * sizeof(double) + sizeof(std::int32_t) + sizeof(std::uint8_t));
}

}  // namespace vibrodem
