// Scene validation: ranges, then the physics that needs derived quantities; messages name file, line, key, value, rule.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

#include "scene_internal.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/scene_names.hpp"
#include "vibrodem/limits.hpp"

namespace vibrodem::scene_detail {
namespace {

std::string value_text(double v) { return fmt(v); }
std::string value_text(std::int64_t v) { return std::to_string(v); }
std::string value_text(int v) { return std::to_string(v); }

class Checker {
 public:
  explicit Checker(const Locator& where) : where_(where) {}

  template <class T>
  void require(bool ok, const std::string& key, T value, const std::string& rule) const {
    if (!ok) fail(where_.at(key, value_text(value)), rule);
  }
  void finite(const std::string& key, double v) const { require(std::isfinite(v), key, v, "must be finite"); }
  void positive(const std::string& key, double v) const {
    finite(key, v);
    require(v > 0, key, v, "must be > 0");
  }
  void non_negative(const std::string& key, double v) const {
    finite(key, v);
    require(v >= 0, key, v, "must be >= 0");
  }
  void unit_interval(const std::string& key, double v) const {
    finite(key, v);
    require(v > 0 && v <= 1, key, v, "must be in (0, 1]");
  }
  template <class T>
  void between(const std::string& key, T v, T lo, T hi) const {
    require(v >= lo && v <= hi, key, v, "must be between " + value_text(lo) + " and " + value_text(hi));
  }

  const Locator& where() const { return where_; }

 private:
  const Locator& where_;
};

void check_contact(const Checker& c, const std::string& table, const ContactParams& p) {
  // k_n > 0; the other fields >= 0.
  for (const ContactField& f : kContactFields) {
    const std::string key = table + "." + f.name;
    if (f.member == &ContactParams::k_n) c.positive(key, p.*f.member);
    else c.non_negative(key, p.*f.member);
  }
}

// gravity, box, drive and the two contact tables.
void check_world_ranges(const Scene& s, const Checker& c) {
  c.non_negative("gravity", s.gravity);
  c.positive("box.width", s.box.width);
  c.positive("box.height", s.box.height);

  // One of gamma and amplitude is derived from the other: blame the one written first.
  if (c.where().written("drive.amplitude")) {
    c.non_negative("drive.amplitude", s.drive.amplitude);
    c.non_negative("drive.gamma", s.drive.gamma);
  } else {
    c.non_negative("drive.gamma", s.drive.gamma);
    c.non_negative("drive.amplitude", s.drive.amplitude);
  }
  c.non_negative("drive.omega", s.drive.omega);
  c.finite("drive.phase", s.drive.phase);
  c.non_negative("drive.ramp_periods", s.drive.ramp_periods);

  check_contact(c, "contact", s.contact);
  check_contact(c, "wall", s.wall);
}

// particles.size_distribution and particles.polydispersity (issue 15): a width that keeps every
// diameter positive, and only for a random pour.
void check_sizes(const Scene& s, const Checker& c) {
  const Scene::Particles& p = s.particles;
  const double w = p.polydispersity;
  const std::string dist = std::string("\"") + size_distribution_name(p.size_distribution) + "\"";
  c.non_negative("particles.polydispersity", w);
  const bool mono = p.size_distribution == SizeDistribution::kMono;
  if ((!mono || w > 0) && p.init != InitKind::kRandom) {
    const std::string why =
        p.init == InitKind::kList
            ? "a list gives each disk its diameter ([[particles.disk]] diameter)"
            : std::string("a lattice needs one size (particles.init = \"") +
                  init_name(p.init).scene +
                  "\"); use particles.init = \"random\" for a polydisperse bed";
    if (!mono)
      fail(c.where().at("particles.size_distribution", dist), "only for a random pour: " + why);
    c.require(false, "particles.polydispersity", w, "only for a random pour: " + why);
  }
  if (mono) {
    c.require(w == 0, "particles.polydispersity", w,
              "needs particles.size_distribution = \"uniform\" or \"normal\" (\"mono\": every disk "
              "particles.diameter)");
    return;
  }
  if (p.size_distribution == SizeDistribution::kUniform)
    c.require(w < 1, "particles.polydispersity", w,
              "must be < 1 with \"uniform\" (diameters in d (1 +- w) must stay > 0)");
  else
    c.require(kNormalTruncation * w < 1, "particles.polydispersity", w,
              "must be < 1/3 with \"normal\" (the truncation at d (1 - 3 w) must stay > 0)");
}

void check_particle_ranges(const Scene& s, const Checker& c) {
  const Scene::Particles& p = s.particles;
  c.between("particles.count", p.count, 1, kMaxCount);
  c.positive("particles.diameter", p.diameter);
  c.positive("particles.density", p.density);
  c.non_negative("particles.pour_height", p.pour_height);
  c.non_negative("particles.jitter", p.jitter);
  c.require(p.jitter <= kMaxJitter, "particles.jitter", p.jitter,
            "must be <= " + value_text(kMaxJitter) +
                " [sqrt(g sigma)]: a perturbation to make crystal runs independent, not a temperature");
  c.positive("particles.settle_speed", p.settle_speed);
  check_sizes(s, c);
  c.non_negative("particles.wall_gap", p.wall_gap);
  c.require(p.wall_gap == 0 || 2 * p.wall_gap <= s.box.width - p.diameter, "particles.wall_gap", p.wall_gap,
            "leaves no room for a disk between the gaps (width - 2 wall_gap < diameter)");
  c.require(p.tracers >= -1, "particles.tracers", p.tracers, "must be >= 0 (or -1: the row nearest mid-bed)");
  for (std::size_t i = 0; i < p.disks.size(); ++i) {
    const std::string item = "particles.disk[" + std::to_string(i) + "]";
    const DiskSpec& d = p.disks[i];
    // diameter > 0; the other fields finite.
    for (const DiskField& f : kDiskFields) {
      const std::string key = item + "." + f.name;
      if (f.member == &DiskSpec::diameter) c.positive(key, d.*f.member);
      else c.finite(key, d.*f.member);
    }
  }
}

// time, neighbour list, output, checkpoints, measurements and safety.
void check_run_ranges(const Scene& s, const Checker& c) {
  const Scene::Time& t = s.time;
  c.non_negative("time.duration", t.duration);
  c.positive("time.periods", t.periods);
  c.between("time.steps_per_contact", t.steps_per_contact, 2, 1'000'000);
  c.non_negative("time.dt", t.dt);

  c.positive("neighbor.skin", s.neighbor.skin);
  c.require(s.neighbor.resort_every >= 0, "neighbor.resort_every", s.neighbor.resort_every, "must be >= 0");

  c.require(s.output.every >= 0, "output.every", s.output.every, "must be >= 0");
  c.between("output.frames_per_period", s.output.frames_per_period, 1, 1'000'000);
  c.non_negative("output.every_periods", s.output.every_periods);
  c.require(!(s.output.every > 0 && s.output.every_periods > 0), "output.every_periods",
            s.output.every_periods, "give output.every (steps) or output.every_periods, not both");
  for (int k : s.output.phases)
    c.require(k >= 0 && k < s.measure.phases_per_period, "output.phases", k,
              "a phase index must be in 0 .. measure.phases_per_period - 1 = " +
                  std::to_string(s.measure.phases_per_period - 1));
  c.require(s.output.phases.empty() || s.drive.omega > 0, "drive.omega", s.drive.omega,
            "output.phases (frames at drive phases) needs drive.omega > 0");
  c.require(s.output.phases.empty() || s.output.every == 0, "output.phases", s.output.every,
            "output.phases does not combine with output.every (steps); use output.every_periods");
  c.between("output.compression", s.output.compression, 0, 9);
  c.non_negative("checkpoint.every_periods", s.checkpoint.every_periods);
  c.require(s.checkpoint.every_periods == 0 || s.drive.omega > 0, "checkpoint.every_periods",
            s.checkpoint.every_periods, "needs drive.omega > 0 (a period is 2 pi / drive.omega)");

  const Scene::Measure& m = s.measure;
  c.between("measure.phases_per_period", m.phases_per_period, 1, 1'000'000);
  c.non_negative("measure.transient_periods", m.transient_periods);
  c.non_negative("measure.surface_depth", m.surface_depth);
  c.positive("measure.slip_threshold", m.slip_threshold);
  c.between("measure.slip_min_neighbors", m.slip_min_neighbors, 1, 12);
  c.positive("measure.neighbor_cutoff", m.neighbor_cutoff);
  c.unit_interval("measure.hex_threshold", m.hex_threshold);
  c.unit_interval("measure.square_threshold", m.square_threshold);

  c.unit_interval("safety.max_overlap", s.safety.max_overlap);
  c.require(s.safety.max_energy_growth == 0 || s.safety.max_energy_growth >= 1, "safety.max_energy_growth",
            s.safety.max_energy_growth, "must be 0 (off) or >= 1 (a factor on the energy bound)");
}

void check_ranges(const Scene& s, const Checker& c) {
  check_world_ranges(s, c);
  check_particle_ranges(s, c);
  check_run_ranges(s, c);
}

std::string disk_text(const DiskSpec& d) {
  return "{x = " + fmt(d.x) + ", z = " + fmt(d.z) + ", diameter = " + fmt(d.diameter) + "}";
}

void check_list(const Scene& s, const Checker& c) {
  const auto& disks = s.particles.disks;
  const double half_w = s.box.width / 2;
  const double shift = s.drive.ramp_periods > 0 ? 0.0 : s.drive.amplitude * std::sin(s.drive.phase);
  const double bottom = -s.box.height / 2 + shift, top = s.box.height / 2 + shift;
  for (std::size_t i = 0; i < disks.size(); ++i) {
    const DiskSpec& d = disks[i];
    const double r = d.diameter / 2;
    const std::string key = "particles.disk[" + std::to_string(i) + "]";
    std::string out;
    if (d.x - r < -half_w - kGeometryTolerance) out = "x - r = " + fmt(d.x - r) + " < -width/2 = " + fmt(-half_w);
    else if (d.x + r > half_w + kGeometryTolerance) out = "x + r = " + fmt(d.x + r) + " > width/2 = " + fmt(half_w);
    else if (d.z - r < bottom - kGeometryTolerance) out = "z - r = " + fmt(d.z - r) + " < bottom = " + fmt(bottom);
    else if (d.z + r > top + kGeometryTolerance) out = "z + r = " + fmt(d.z + r) + " > lid = " + fmt(top);
    if (!out.empty()) fail(c.where().at(key, disk_text(d)), "outside the box at t = 0 (" + out + ")");
  }

  // Sweep in x; report the overlapping pair whose later disk comes first.
  std::vector<std::size_t> order(disks.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return disks[a].x < disks[b].x; });
  const double r_max = diameter_range(s).second / 2;
  std::size_t first = 0, second = disks.size();
  double worst = 0;
  for (std::size_t a = 0; a < order.size(); ++a) {
    const DiskSpec& p = disks[order[a]];
    for (std::size_t b = a + 1; b < order.size() && disks[order[b]].x - p.x < p.diameter / 2 + r_max; ++b) {
      const DiskSpec& q = disks[order[b]];
      const double overlap = (p.diameter + q.diameter) / 2 - std::hypot(p.x - q.x, p.z - q.z);
      if (overlap <= kGeometryTolerance) continue;
      const std::size_t lo = std::min(order[a], order[b]), hi = std::max(order[a], order[b]);
      if (hi < second || (hi == second && lo < first)) {
        first = lo;
        second = hi;
        worst = overlap;
      }
    }
  }
  if (second < disks.size())
    fail(c.where().at("particles.disk[" + std::to_string(second) + "]", disk_text(disks[second])),
         "overlaps particles.disk[" + std::to_string(first) + "] by " + fmt(worst));
}

void check_fit(const Scene& s, const Checker& c) {
  const Scene::Particles& p = s.particles;
  const double d = p.diameter;
  const double room = s.box.height - 2 * s.drive.amplitude;  // height left by the drive
  const double row = d * std::sqrt(3.0) / 2;
  const std::string room_text = "height - 2 amplitude = " + fmt(room);
  const double width = s.box.width - 2 * p.wall_gap;  // the crystals' room
  if (p.init == InitKind::kCrystalA) {
    const auto wide = static_cast<std::int64_t>(std::floor(width / d + kGeometryTolerance));
    const auto narrow = static_cast<std::int64_t>(std::floor(width / d - 0.5 + kGeometryTolerance));
    const auto rows = static_cast<std::int64_t>(std::floor((room - d) / row + kGeometryTolerance)) + 1;
    const std::int64_t capacity = (rows + 1) / 2 * wide + rows / 2 * narrow;
    c.require(p.count <= capacity, "particles.count", p.count,
              "more disks than fit: a crystal-a lattice holds at most " + std::to_string(capacity) + " (" +
                  std::to_string(rows) + " rows of " + std::to_string(wide) + "/" + std::to_string(narrow) +
                  " in " + room_text + ")");
  } else if (p.init == InitKind::kCrystalB) {
    const auto columns = static_cast<std::int64_t>(std::floor((width - d) / row + kGeometryTolerance)) + 1;
    const auto tall = static_cast<std::int64_t>(std::floor(room / d + kGeometryTolerance));
    const auto short_ = static_cast<std::int64_t>(std::floor(room / d - 0.5 + kGeometryTolerance));
    const std::int64_t capacity = (columns + 1) / 2 * tall + columns / 2 * short_;
    c.require(p.count <= capacity, "particles.count", p.count,
              "more disks than fit: a crystal-b lattice holds at most " + std::to_string(capacity) + " (" +
                  std::to_string(columns) + " columns of " + std::to_string(tall) + "/" +
                  std::to_string(short_) + " in " + room_text + ")");
  } else if (p.init == InitKind::kRandom) {
    // The mean of d^2 over the size distribution: uniform 1 + w^2/3, normal at most 1 + w^2.
    const double w = p.polydispersity;
    const double spread = p.size_distribution == SizeDistribution::kUniform  ? 1 + w * w / 3
                          : p.size_distribution == SizeDistribution::kNormal ? 1 + w * w
                                                                             : 1.0;
    const double fraction = p.count * kPi * d * d / 4 * spread / (s.box.width * room);
    c.require(fraction <= kMaxRandomFraction, "particles.count", p.count,
              "more disks than fit: area fraction N pi d^2/4 / (width (height - 2 amplitude)) = " +
                  fmt(fraction) + " exceeds " + fmt(kMaxRandomFraction));
  }
}

// The start-up trap (docs/lammps.md): a crystal spanning the box exactly, in a driven box with
// static frictional side walls, is held at its sides while the plate pushes it: it is squeezed
// (overlaps ~0.013 d), breaks and flies up to the lid in the first periods.
void check_locked_crystal(const Scene& s, const Checker& c) {
  const Scene::Particles& p = s.particles;
  if (p.init != InitKind::kCrystalA && p.init != InitKind::kCrystalB) return;
  if (p.allow_locked_crystal || s.drive.move_side_walls || s.wall.mu <= 0) return;
  if (s.drive.amplitude <= 0 && s.drive.gamma <= 0) return;
  const auto [left, right] = crystal_side_gaps(s);
  const double touching = kLockedCrystalGap * p.diameter;
  if (left < touching && right < touching)
    fail(c.where().at("particles.init", std::string("\"") + init_name(p.init).scene + "\""),
         "the crystal touches both side walls (gaps " + fmt(left) + " and " + fmt(right) +
             " < " + fmt(touching) + "), which are static (drive.move_side_walls = false) and "
             "frictional (wall.mu = " + fmt(s.wall.mu) + "): the plate squeezes the locked crystal "
             "and it breaks up violently in the first periods; leave a gap "
             "(particles.wall_gap = 0.05), move the side walls, or set "
             "particles.allow_locked_crystal = true to run it anyway");
}

void check_physics(const Scene& s, const Checker& c) {
  const auto [d_min, d_max] = diameter_range(s);
  const double m = disk_mass(s, d_min);

  // Overdamped contacts: gamma_n^2/4 >= k_n/m_eff (disk-disk m_eff = m/2, wall m_eff = m).
  const double rate = s.contact.k_n / (m / 2);
  c.require(s.contact.gamma_n * s.contact.gamma_n / 4 < rate, "contact.gamma_n", s.contact.gamma_n,
            "overdamped (gamma_n^2/4 >= k_n/m_eff = " + fmt(rate) + "); at most " + fmt(std::sqrt(4 * rate)));
  const double wall_rate = s.wall.k_n / m;
  c.require(s.wall.gamma_n * s.wall.gamma_n / 4 < wall_rate, "wall.gamma_n", s.wall.gamma_n,
            "wall contacts overdamped (gamma_n^2/4 >= k_n/m_eff = " + fmt(wall_rate) +
                ", m_eff = m against a wall); at most " + fmt(std::sqrt(4 * wall_rate)));

  if (s.time.dt > 0) {
    const bool wall_stiffer = wall_rate > rate;
    const double limit = 2 / std::sqrt(std::max(rate, wall_rate));
    c.require(s.time.dt < limit, "time.dt", s.time.dt,
              "dt = " + fmt(s.time.dt) + (s.time.dt == limit ? " is exactly" : " exceeds") + " the stability limit 2/sqrt(k_n/m_eff) = " + fmt(limit) + " of the normal spring (" +
                  (wall_stiffer ? "disk-wall, m_eff = " + fmt(m) : "disk-disk, m_eff = " + fmt(m / 2)) + ")" +
                  (s.time.dt == limit ? "; dt must be below it" : ""));
    const double t_c = std::min(contact_time(s.contact, m / 2), contact_time(s.wall, m));
    c.require(s.time.dt <= t_c / 2, "time.dt", s.time.dt,
              "fewer than 2 steps per contact (t_c = " + fmt(t_c) + ", so dt <= " + fmt(t_c / 2) + ")");
  }
  if (s.time.integrator == IntegratorKind::kGear4) {
    // 5-value Gear on a damped spring: unstable above omega dt ~ 1.1 / 0.92 / 0.77 at
    // gamma_n/omega = 0 / 0.1 / 0.2 (src/engine/gear.cpp); the rule is a fit below those.
    const auto gear_limit = [](double k_n, double gamma_n, double m_eff) {
      const double w = std::sqrt(k_n / m_eff);
      return 1.05 / (1 + 3.5 * gamma_n / w) / w;
    };
    const double limit = std::min(gear_limit(s.contact.k_n, s.contact.gamma_n, m / 2),
                                  gear_limit(s.wall.k_n, s.wall.gamma_n, m));
    const double dt = derive(s).dt;
    const std::string rule = "dt = " + fmt(dt) + " exceeds the stability limit " + fmt(limit) +
                             " of time.integrator = \"gear4\" (omega dt < 1.05 / (1 + 3.5 gamma_n/omega), "
                             "omega = sqrt(k_n/m_eff))";
    if (s.time.dt > 0) c.require(dt < limit, "time.dt", s.time.dt, rule);
    else c.require(dt < limit, "time.steps_per_contact", s.time.steps_per_contact, rule);
  }
  if (s.time.duration == 0 && s.drive.omega == 0) {
    const std::string rule = "a run measured in time.periods needs drive.omega > 0 (a period is 2 pi/omega); "
                             "give time.duration instead";
    if (c.where().written("time.periods")) c.require(false, "time.periods", s.time.periods, rule);
    c.require(false, "drive.omega", s.drive.omega, rule);
  }

  c.require(s.box.width >= d_max, "box.width", s.box.width,
            "narrower than one disk diameter (" + fmt(d_max) + ")");
  const double room = s.box.height - 2 * s.drive.amplitude;
  c.require(room >= d_max, "box.height", s.box.height,
            "no room for a disk: height - 2 amplitude = " + fmt(room) + " < diameter " + fmt(d_max));

  if (s.particles.init == InitKind::kList) {
    c.require(s.particles.count == static_cast<int>(s.particles.disks.size()), "particles.count",
              s.particles.count,
              "does not match the " + std::to_string(s.particles.disks.size()) + " particles.disk entries");
    check_list(s, c);
  } else {
    check_fit(s, c);
    check_locked_crystal(s, c);
  }
  c.require(s.particles.tracers <= s.particles.count, "particles.tracers", s.particles.tracers,
            "more tracers than disks (particles.count = " + std::to_string(s.particles.count) + ")");
  c.require(s.measure.neighbor_cutoff >= d_min, "measure.neighbor_cutoff", s.measure.neighbor_cutoff,
            "smaller than the disk diameter " + fmt(d_min) + " (touching disks would not be neighbours)");
}

}  // namespace

void check_scene(const Scene& s, const Locator& where) {
  const Checker c(where);
  // Issue 13: derived quantities (steps, cells, memory, energies) checked by include/vibrodem/limits.hpp.
  const KeyWhere keys{[&](const std::string& k, const std::string& v) { return where.at(k, v); },
                      [&](const std::string& k) { return where.written(k); }};
  check_ranges(s, c);
  check_geometry_limits(s, keys);  // before check_fit counts lattice sites in integers
  check_physics(s, c);
  check_derived_limits(s, keys);
}

}  // namespace vibrodem::scene_detail
