// Limits on derived quantities: every count of steps, cells or bytes a scene implies is checked
// in floating point before it is converted to an integer or allocated (docs/long_runs.md "Limits").
#include "vibrodem/limits.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace vibrodem {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Engine memory per disk: columns, pair lists, contact history, frame buffers (vibrodem info
// of examples/default.toml with 400 disks reports about 0.9 kB per disk).
constexpr double kBytesPerDisk = 2048;
constexpr double kBytesPerCell = 8;

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// A key that may be blamed for a derived quantity, with how far it pushed it (>= 1: more than
// the default scene would).
struct Suspect {
  std::string key;
  double value;
  double factor;
};

// The written key that pushed hardest; the first suspect when none was written.
const Suspect& pick(const KeyWhere& where, const std::vector<Suspect>& suspects) {
  const Suspect* best = nullptr;
  for (const Suspect& s : suspects)
    if (where.written(s.key) && (!best || !(s.factor <= best->factor))) best = &s;
  return best ? *best : suspects.front();
}

[[noreturn]] void refuse(const KeyWhere& where, const Suspect& s, const std::string& rule) {
  throw SceneError(where.at(s.key, fmt(s.value)) + ": " + rule);
}

double largest_diameter(const Scene& s) { return diameter_bounds(s).second; }

// The keys that make dt small: an explicit time.dt, else what sets the contact time.
std::vector<Suspect> dt_suspects(const Scene& s, double dt) {
  const double ref_dt = 4.4e-5;  // examples/default.toml
  if (s.time.dt > 0) return {{"time.dt", s.time.dt, ref_dt / dt}};
  return {{"time.steps_per_contact", static_cast<double>(s.time.steps_per_contact), s.time.steps_per_contact / 50.0},
          {"contact.k_n", s.contact.k_n, std::sqrt(s.contact.k_n / 1e6)},
          {"wall.k_n", s.wall.k_n, std::sqrt(s.wall.k_n / 1e6)},
          {"particles.density", s.particles.density, std::sqrt(1.2732395447351628 / s.particles.density)},
          {"particles.diameter", s.particles.diameter, 1 / s.particles.diameter}};
}

// The keys that make the run long: the duration, or periods and the drive frequency.
std::vector<Suspect> duration_suspects(const Scene& s) {
  if (s.time.duration > 0) return {{"time.duration", s.time.duration, s.time.duration / 18.85}};
  return {{"time.periods", s.time.periods, s.time.periods / 3.0},
          {"drive.omega", s.drive.omega, 1 / s.drive.omega}};
}

// Does anything in the scene count in drive periods?
bool uses_period(const Scene& s) {
  const auto& m = s.measure;
  return s.drive.amplitude > 0 || s.drive.gamma > 0 || s.time.duration == 0 || m.tracers ||
         m.temperature || m.slip || m.order || s.output.every_periods > 0 || !s.output.phases.empty() ||
         s.checkpoint.every_periods > 0;
}

}  // namespace

void check_geometry_limits(const Scene& s, const KeyWhere& where) {
  const double d = s.particles.diameter, d_max = largest_diameter(s);
  const double amplitude = s.drive.amplitude > 0 ? s.drive.amplitude
                           : (s.drive.gamma > 0 && s.drive.omega > 0)
                               ? s.drive.gamma * s.gravity / (s.drive.omega * s.drive.omega)
                               : 0.0;
  const std::string limit_side = fmt(Limits::kMaxLatticeSide);

  // Disks along a side of the box (the crystal lattice counts them in 64-bit integers).
  if (s.particles.init == InitKind::kCrystalA || s.particles.init == InitKind::kCrystalB) {
    const double across = s.box.width / d, up = (s.box.height - 2 * amplitude) / d;
    if (!(across <= Limits::kMaxLatticeSide))
      refuse(where, pick(where, {{"box.width", s.box.width, s.box.width / 20}, {"particles.diameter", d, 1 / d}}),
             "the box is " + fmt(across) + " disk diameters wide (box.width / particles.diameter); at most " +
                 limit_side);
    if (!(up <= Limits::kMaxLatticeSide))
      refuse(where,
             pick(where, {{"box.height", s.box.height, s.box.height / 100}, {"particles.diameter", d, 1 / d}}),
             "the box is " + fmt(up) + " disk diameters tall ((box.height - 2 amplitude) / particles.diameter); "
             "at most " + limit_side);
  }

  // The engine's cell grid covers the box over its whole stroke (src/simulation.cpp).
  const double cell = 2 * (d_max / 2) + s.neighbor.skin;
  const double stroke = s.box.height + 2 * amplitude + 2;
  const double cells = std::max(1.0, std::floor(s.box.width / cell)) * std::max(1.0, std::floor(stroke / cell));
  const std::vector<Suspect> grid = {{"box.width", s.box.width, s.box.width / 20},
                                     {"box.height", s.box.height, s.box.height / 100},
                                     {"particles.diameter", d, 1.2 / cell},
                                     {"neighbor.skin", s.neighbor.skin, 1.2 / cell}};
  if (!(cells <= static_cast<double>(Limits::kMaxCells)))
    refuse(where, pick(where, grid),
           "the neighbour grid would have " + fmt(cells) + " cells (box.width x (box.height + 2 amplitude + 2) "
           "in cells of diameter + neighbor.skin = " + fmt(cell) + "); at most " +
               std::to_string(Limits::kMaxCells));

  // The random pour places disks on a grid of one diameter (src/initial_state.cpp).
  if (s.particles.init == InitKind::kRandom) {
    const double n = s.particles.count;
    const double pour = s.particles.pour_height > 0 ? s.particles.pour_height
                                                    : std::max(2 * d, n * kPi * d * d / 4 / (0.35 * s.box.width) + d);
    const double pour_cells = std::max(1.0, std::floor(s.box.width / d)) * (std::floor(pour / d) + 1);
    if (!(pour_cells <= static_cast<double>(Limits::kMaxCells)))
      refuse(where,
             pick(where, {{"particles.pour_height", s.particles.pour_height, s.particles.pour_height / 100},
                          {"box.width", s.box.width, s.box.width / 20},
                          {"particles.diameter", d, 1 / d}}),
             "the pour region (box.width x pour height " + fmt(pour) + ") would be " + fmt(pour_cells) +
                 " cells of one diameter; at most " + std::to_string(Limits::kMaxCells));
  }

  const double bytes = cells * kBytesPerCell + s.particles.count * kBytesPerDisk;
  if (!(bytes <= Limits::kMaxMemoryBytes)) {
    std::vector<Suspect> all = grid;
    all.insert(all.begin(), {"particles.count", static_cast<double>(s.particles.count), s.particles.count / 400.0});
    refuse(where, pick(where, all),
           "the engine would need about " + fmt(bytes / (1ull << 30)) + " GiB (" + fmt(cells) + " cells, " +
               std::to_string(s.particles.count) + " disks); at most " + fmt(Limits::kMaxMemoryBytes / (1ull << 30)) +
               " GiB");
  }
}

namespace {

// dt, steps per period, total steps, and the step numbers of samples, frames and checkpoints.
void check_step_limits(const Scene& s, const Derived& d, const KeyWhere& where) {
  const std::string max_steps = fmt(static_cast<double>(Limits::kMaxTotalSteps));

  if (!(d.dt > 0 && std::isfinite(d.dt)))
    refuse(where, pick(where, dt_suspects(s, d.dt)),
           "the time step dt = " + fmt(d.dt) + " is not a positive finite number");

  // A drive period must be resolved; below one step per period the run has no steps at all.
  if (d.period > 0 && uses_period(s) && !(d.steps_per_period >= Limits::kMinStepsPerPeriod)) {
    std::vector<Suspect> suspects = {{"drive.omega", s.drive.omega, s.drive.omega}};
    for (const Suspect& x : dt_suspects(s, d.dt)) suspects.push_back({x.key, x.value, 1 / x.factor});
    refuse(where, pick(where, suspects),
           "a drive period (2 pi / drive.omega = " + fmt(d.period) + ") is only " + fmt(d.steps_per_period) +
               " time steps of dt = " + fmt(d.dt) + "; at least " + fmt(Limits::kMinStepsPerPeriod) +
               " steps per period are needed to resolve the drive");
  }

  // Total steps: at least one, at most kMaxTotalSteps; blamed on the side that pushed hardest.
  const double steps = d.duration / d.dt;
  if (!(steps <= static_cast<double>(Limits::kMaxTotalSteps)) || !(steps >= 0.5)) {
    const std::vector<Suspect> long_side = duration_suspects(s);
    const std::vector<Suspect> dt_side = dt_suspects(s, d.dt);
    const bool too_few = steps >= 0 && steps < 0.5;
    // Too few steps: the key that made the run short (or dt long) pushed hardest the other way.
    const auto invert = [&](std::vector<Suspect> v) {
      if (too_few)
        for (Suspect& x : v) x.factor = 1 / x.factor;
      return v;
    };
    const std::vector<Suspect> long_blame = invert(long_side), dt_blame = invert(dt_side);
    const Suspect& by_duration = pick(where, long_blame);
    const Suspect& by_dt = pick(where, dt_blame);
    const bool blame_duration = too_few || !where.written(by_dt.key) ||
                                (where.written(by_duration.key) && by_duration.factor >= by_dt.factor);
    const std::string what = "the run would be duration / dt = " + fmt(d.duration) + " / " + fmt(d.dt) + " = " +
                             fmt(steps) + " steps";
    refuse(where, blame_duration ? by_duration : by_dt,
           too_few ? what + "; a run needs at least one step" : what + "; at most " + max_steps);
  }

  // Sampling, frames and checkpoints counted in periods become step numbers.
  const auto in_steps = [&](const char* key, double periods, const std::string& what) {
    const double n = periods * d.steps_per_period;
    if (!(n <= static_cast<double>(Limits::kMaxTotalSteps)))
      refuse(where, {key, periods, 1}, what + " " + fmt(n) + " steps (" + fmt(periods) + " periods of " +
                                           fmt(d.steps_per_period) + " steps); at most " + max_steps);
  };
  const auto& m = s.measure;
  if (m.tracers || m.temperature || m.slip || m.order)
    in_steps("measure.transient_periods", m.transient_periods, "the first sample would come after");
  in_steps("output.every_periods", s.output.every_periods, "a frame every");
  in_steps("checkpoint.every_periods", s.checkpoint.every_periods, "a checkpoint every");
  if (s.output.every > Limits::kMaxTotalSteps)
    refuse(where, {"output.every", static_cast<double>(s.output.every), 1}, "at most " + max_steps);
}

// A random pour settles under gravity for t_max = 50 + 5 sqrt(2 pour_height / g) (src/initial_state.cpp).
void check_settling(const Scene& s, const Derived& d, const KeyWhere& where) {
  if (s.particles.init == InitKind::kRandom) {
    if (!(s.gravity > 0))
      refuse(where, {"gravity", s.gravity, 1},
             "particles.init = \"random\" settles the pour under gravity; it needs gravity > 0");
    const double pd = s.particles.diameter;
    const double pour = s.particles.pour_height > 0
                            ? s.particles.pour_height
                            : std::max(2 * pd, s.particles.count * kPi * pd * pd / 4 / (0.35 * s.box.width) + pd);
    const double t_settle = 2 * (50 + 5 * std::sqrt(2 * pour / s.gravity));  // two stages
    const double settle_steps = t_settle / d.dt;
    if (!(settle_steps <= static_cast<double>(Limits::kMaxSettleSteps)))
      refuse(where,
             pick(where, {{"particles.pour_height", s.particles.pour_height, s.particles.pour_height / 100},
                          {"gravity", s.gravity, 1 / s.gravity},
                          {"particles.count", static_cast<double>(s.particles.count), s.particles.count / 400.0}}),
             "settling the random pour could take t = " + fmt(t_settle) + ", " + fmt(settle_steps) +
                 " steps of dt = " + fmt(d.dt) + "; at most " + fmt(static_cast<double>(Limits::kMaxSettleSteps)));
  }
}

// Initial energy: kinetic energy of listed disks and the potential energy in the box.
void check_energy_limits(const Scene& s, const Derived& d, const KeyWhere& where) {
  const double g_h = s.gravity * (s.box.height + 2 * d.amplitude);
  const double potential = s.particles.count * d.particle_mass * g_h;
  if (!(potential <= Limits::kMaxEnergy))
    refuse(where,
           pick(where, {{"gravity", s.gravity, s.gravity}, {"box.height", s.box.height, s.box.height / 100},
                        {"particles.density", s.particles.density, s.particles.density}}),
           "the potential energy N m g (height + 2 amplitude) = " + fmt(potential) + " is out of range; at most " +
               fmt(Limits::kMaxEnergy));
  const double drive = s.particles.count * d.particle_mass * std::pow(d.amplitude * s.drive.omega, 2) / 2;
  if (!(drive <= Limits::kMaxEnergy))
    refuse(where,
           pick(where, {{"drive.amplitude", s.drive.amplitude, 1}, {"drive.gamma", s.drive.gamma, 1},
                        {"drive.omega", s.drive.omega, 1}}),
           "the drive's kinetic energy scale N m (A omega)^2 / 2 = " + fmt(drive) + " is out of range; at most " +
               fmt(Limits::kMaxEnergy));
  for (std::size_t i = 0; i < s.particles.disks.size(); ++i) {
    const DiskSpec& disk = s.particles.disks[i];
    const double m = s.particles.density * kPi * disk.diameter * disk.diameter / 4;
    const double inertia = m * disk.diameter * disk.diameter / 8;
    const double e = m * (disk.vx * disk.vx + disk.vz * disk.vz) / 2 + inertia * disk.omega * disk.omega / 2;
    if (!(e <= Limits::kMaxEnergy)) {
      const std::string key = "particles.disk[" + std::to_string(i) + "]";
      throw SceneError(where.at(key, "{vx = " + fmt(disk.vx) + ", vz = " + fmt(disk.vz) + ", omega = " +
                                         fmt(disk.omega) + "}") +
                       ": kinetic energy m v^2/2 + I omega^2/2 = " + fmt(e) + " is out of range; at most " +
                       fmt(Limits::kMaxEnergy));
    }
  }
}

}  // namespace

void check_derived_limits(const Scene& s, const KeyWhere& where) {
  const Derived d = derive(s);
  check_step_limits(s, d, where);
  check_settling(s, d, where);
  check_energy_limits(s, d, where);
}

}  // namespace vibrodem
