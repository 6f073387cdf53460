// A few steps of a small bed through the installed library: a scene from text, the initial
// disks, Simulation::advance; exits 0 when the step count is right and the energy finite.
#include <cmath>
#include <cstdio>

#include <vibrodem/initial_state.hpp>
#include <vibrodem/scene.hpp>
#include <vibrodem/simulation.hpp>

int main() {
  const vibrodem::Scene scene = vibrodem::parse_scene(
      "[particles]\ncount = 40\n[drive]\ngamma = 2.0\n[time]\nperiods = 1\n", "consumer.toml");
  const auto disks = vibrodem::make_initial_disks(scene);
  vibrodem::Simulation sim(scene, disks, 1);
  sim.advance(200);
  const double energy = sim.kinetic_energy() + sim.potential_energy();
  std::printf("consumer: %zu disks, %lld steps, t = %.6g, energy %.6g\n", sim.particles().size(),
              static_cast<long long>(sim.step_count()), sim.time(), energy);
  return sim.step_count() == 200 && sim.particles().size() == 40 && std::isfinite(energy) ? 0 : 1;
}
