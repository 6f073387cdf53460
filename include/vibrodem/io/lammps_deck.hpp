// LAMMPS input deck and data file equivalent to a vibrodem scene (docs/lammps.md).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "vibrodem/scene.hpp"

namespace vibrodem {

// The scene asks for something the deck cannot express (a drive phase other than -pi/2, an
// amplitude ramp); the message names the key and the value that would match.
class ExportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LammpsDeckOptions {
  std::string data_file = "data.vibrodem";  // name of the data file, as read_data sees it
  std::int64_t dump_every = 0;              // steps between dump frames (0: measure.phases_per_period per period)
  std::string dump_file = "traj.lammpstrj";
};

struct LammpsDeck {
  std::string input;                 // in.vibrodem
  std::string data;                  // data.vibrodem
  std::vector<std::string> unmatched;  // what LAMMPS does differently (also in the deck's comment block)
  std::int64_t steps = 0;            // the run's steps
  std::int64_t dump_every = 0;
};

// The deck for the scene started from `disks` (its initial state, make_initial_disks):
//   vibrodem (x, z, omega)      -> LAMMPS (x, y, omegaz), 2D, atom_style sphere, units lj;
//   mass m_i                    -> density m_i / (4/3 pi r_i^3) (read_data uses the volume in 2D too);
//   I = m sigma^2 / 8           -> fix nve/sphere disc (I = m r^2 / 2);
//   contact and wall parameters -> pair gran/hooke/history and fix wall/gran hooke/history with
//                                  the same k_n, k_t, gamma_n, gamma_t, mu (both multiply the
//                                  damping rates by m_eff); k_t = 0 -> the spring-less hooke styles;
//   z_b = -Lz/2 + A sin(omega t - pi/2) -> wiggle y A 2pi/omega of a yplane at -Lz/2 - A
//                                  (LAMMPS: lo + A (1 - cos omega t));
//   moving side walls           -> xplane walls with wiggle y (their velocity only); the lid with
//                                  the bottom in one yplane lo hi fix, or static.
// Throws ExportError for a driven scene whose phase is not -pi/2 or that ramps the amplitude.
LammpsDeck lammps_deck(const Scene& scene, const std::vector<DiskSpec>& disks,
                       const LammpsDeckOptions& options = {});

// Writes DIR/in.vibrodem and DIR/<options.data_file> (DIR is created). Returns the deck.
LammpsDeck write_lammps_deck(const Scene& scene, const std::vector<DiskSpec>& disks, const std::string& dir,
                             const LammpsDeckOptions& options = {});

}  // namespace vibrodem
