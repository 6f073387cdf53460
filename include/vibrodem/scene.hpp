// Scene: every parameter of a run, parsed once from TOML into a validated value type.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vibrodem {

// Raised for any bad scene: the message names the file, line, key, value and rule,
// e.g. "scene.toml:14: contact.gamma_n = 3000: overdamped (...); at most 2828".
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where a new contact's tangential spring starts (docs/model.md, docs/accuracy.md):
//   kTouch (default): at the moment of touch, interpolated within the step from the overlap
//     and the approach speed, with the Coulomb cone of that moment; then advanced over the
//     part of the step spent in contact;
//   kStep: at the first in-contact step, with the cone of that step (the classic
//     Cundall-Strack start; first order in dt when a contact starts by sliding).
enum class ContactOnset { kTouch, kStep };

// Linear spring-dashpot with Coulomb-capped tangential spring (docs/model.md, contact model).
struct ContactParams {
  double k_n = 1e6;      // normal stiffness [m g / sigma]
  double k_t = 1e4;      // tangential stiffness [m g / sigma]
  double gamma_n = 100;  // normal damping rate [sqrt(g / sigma)]
  double gamma_t = 100;  // tangential damping rate [sqrt(g / sigma)]
  double mu = 0.6;       // static friction coefficient
  bool clamp_normal = false;  // clamp F_n >= 0 (not the paper's default)
  ContactOnset onset = ContactOnset::kTouch;  // contact.onset = "touch" | "step"
};

// One disk of an explicit list (particles.init = "list").
struct DiskSpec {
  double x = 0, z = 0, vx = 0, vz = 0, omega = 0, diameter = 1;
  bool tracer = false;
};

enum class InitKind { kCrystalA, kCrystalB, kRandom, kList };
// Diameters of a random pour (particles.size_distribution; docs/model.md): all
// particles.diameter, uniform in d (1 +- w), or Gaussian with sd w d truncated at +-3 sd
// (w = particles.polydispersity).
enum class SizeDistribution { kMono, kUniform, kNormal };
// A truncated Gaussian keeps |diameter - d| <= this many standard deviations.
inline constexpr double kNormalTruncation = 3.0;
enum class IntegratorKind { kVelocityVerlet, kSemiImplicitEuler, kGear4 };

struct Scene {
  std::string source = "<defaults>";  // file the scene came from
  std::string text;                   // the scene file as given (stored in the output)
  std::vector<std::pair<std::string, std::string>> overrides;  // --set KEY=VALUE, in order

  double gravity = 1.0;  // g; 0 for collision tests

  struct Box {
    double width = 20.0;    // Lx
    double height = 100.0;  // Lz
  } box;

  // z_b(t) = -Lz/2 + A(t) sin(omega t + phase); A ramps linearly from 0 over ramp_periods.
  struct Drive {
    double amplitude = 0.0;  // A [sigma]; derived from gamma when only gamma is given
    double gamma = 0.0;      // Gamma = A omega^2 / g
    double omega = 1.0;      // [1 / t0]
    double phase = 0.0;      // start phase [rad]
    double ramp_periods = 0.0;
    bool move_side_walls = true;  // side walls and lid move with the bottom (the experiment)
  } drive;

  ContactParams contact;  // disk-disk
  ContactParams wall;     // disk-wall (defaults to contact unless [wall] overrides)

  struct Particles {
    int count = 200;
    double diameter = 1.0;
    double density = 4.0 / 3.14159265358979323846;  // mass = density * pi d^2 / 4 (so m = 1 for d = 1)
    InitKind init = InitKind::kCrystalA;
    std::uint64_t seed = 1;  // random pour; crystals: seed of the velocity jitter (0: none)
    // Crystals: each disk starts with velocity components uniform in
    // [-jitter, jitter] sqrt(g sigma), net momentum removed (0: at rest; docs/model.md).
    double jitter = 1e-3;
    // Random pour: the distribution of the diameters around `diameter` and its relative
    // width w (uniform: d (1 +- w); normal: sd w d, truncated at kNormalTruncation sd).
    SizeDistribution size_distribution = SizeDistribution::kMono;
    double polydispersity = 0.0;
    std::vector<DiskSpec> disks;  // init = list
    double pour_height = 0.0;     // random: height of the pour region (0 = chosen automatically)
    double settle_speed = 1e-3;   // random: at rest when max |v| < settle_speed [sqrt(g sigma)]
    int tracers = -1;             // -1: the disks of the row nearest mid-bed
    // Crystals: at least this gap between the lattice and each side wall [sigma] (the rows
    // hold as many disks as fit in width - 2 wall_gap, centred).
    double wall_gap = 0.0;
    // A crystal touching both static, frictional side walls of a driven box is refused
    // (the start-up trap, docs/lammps.md) unless this is set.
    bool allow_locked_crystal = false;
  } particles;

  struct Time {
    double duration = 0.0;       // simulated time [t0]; 0 = use periods
    double periods = 1.0;        // used when duration = 0
    int steps_per_contact = 50;  // dt = t_c / steps_per_contact
    double dt = 0.0;             // explicit dt (0 = derive)
    IntegratorKind integrator = IntegratorKind::kVelocityVerlet;
  } time;

  struct Neighbor {
    double skin = 0.2;      // Verlet skin [sigma]
    int resort_every = 10;  // re-sort by cell every this many list rebuilds (0 = never)
  } neighbor;

  struct Output {
    std::string file;             // H5MD path ("" = no trajectory file)
    std::int64_t every = 0;       // steps between frames (0 = frames_per_period)
    int frames_per_period = 10;   // used when every = 0 (and the box is driven)
    // Long runs (docs/long_runs.md): a frame every this many periods (0 = off; overrides
    // frames_per_period; not with every); with phases, at those phase indices (of
    // measure.phases_per_period per period) of every every_periods-th period (default 1).
    double every_periods = 0.0;
    std::vector<int> phases;
    int compression = 0;          // deflate level 0-9 of the trajectory's datasets
    bool xdmf = true;             // FILE.xdmf beside FILE.h5 for ParaView (docs/visualise.md)
  } output;

  // Checkpoints for restart (vibrodem resume; docs/long_runs.md).
  struct Checkpointing {
    std::string file;             // "" = no checkpoints
    double every_periods = 0.0;   // also one every this many periods (0 = only at the end and on a signal)
  } checkpoint;

  struct Measure {
    bool tracers = false;
    bool temperature = false;
    bool slip = false;
    bool order = false;
    // Force of each wall on the bed, averaged over the steps between samples (docs/model.md).
    bool wall_forces = false;
    int phases_per_period = 16;
    double transient_periods = 0.0;
    double surface_depth = 10.0;   // bulk: farther than this below the free surface
    double slip_threshold = 0.2;   // relative displacement that counts as slip [sigma]
    int slip_min_neighbors = 2;
    double neighbor_cutoff = 1.2;  // nearest neighbours: centres closer than this [sigma]
    double hex_threshold = 0.7;    // |psi_6| above this: hexagonal
    double square_threshold = 0.7; // |psi_4| above this (and not hexagonal): square
  } measure;

  struct Safety {
    double max_overlap = 0.1;  // stop when an overlap exceeds this fraction of the pair's d
    // Stop when the bed's energy exceeds this factor times what it started with plus what
    // gravity and the drive can supply (include/vibrodem/safety.hpp); 0 = no check.
    double max_energy_growth = 0.0;
  } safety;
};

// Quantities derived from a scene (vibrodem info prints these).
struct Derived {
  double m_eff = 0.5;        // disk-disk effective mass of two average disks
  double t_c = 0.0;          // disk-disk contact duration
  double t_c_wall = 0.0;     // disk-wall contact duration (m_eff = m)
  double e_n = 0.0;          // disk-disk normal restitution
  double e_n_wall = 0.0;
  double dt = 0.0;
  double dt_limit = 0.0;     // stability limit of the stiffest spring (2 / omega_max)
  double period = 0.0;       // 2 pi / omega (0 when omega = 0)
  double steps_per_period = 0.0;
  std::int64_t total_steps = 0;
  double duration = 0.0;
  double amplitude = 0.0;
  double gamma = 0.0;        // A omega^2 / g
  double k_m = 0.0;          // A^2 omega^2 / (sigma g)
  double n_layers = 0.0;     // N_l = N / Lx
  double particle_mass = 1.0;
};

// Parse and validate a scene file; overrides are dotted keys "a.b=value" applied
// as if written in the file. Throws SceneError.
Scene load_scene(const std::string& path,
                 const std::vector<std::string>& overrides = {});
// Same, from text in memory (source names it in messages).
Scene parse_scene(const std::string& text, const std::string& source,
                  const std::vector<std::string>& overrides = {});
// Physical checks that need derived quantities (overdamped, dt limit, fit).
// Called by load/parse_scene; callable after editing a Scene in code.
void validate_scene(const Scene& scene);
Derived derive(const Scene& scene);
// The smallest and largest diameter the scene's bed can hold: of the list, of the size
// distribution's support (random pour), else particles.diameter.
std::pair<double, double> diameter_bounds(const Scene& scene);

}  // namespace vibrodem
