// H5mdTrajectory: a vibrodem H5MD trajectory (io/h5md_writer.hpp) opened for reading, frame by
// frame: what `vibrodem export TRAJ.h5 --format extxyz|lammps-dump|xdmf` reads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace vibrodem {

// A file that is not a usable vibrodem trajectory: missing, not HDF5, another program's HDF5
// (no /h5md/creator "vibrodem", a missing or misshapen /particles/all element), or a frame out
// of range. The message names the file and the problem.
class TrajectoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One frame, ordered by disk id (the writer stores snapshots in id order).
struct TrajectoryFrame {
  std::int64_t step = 0;
  double time = 0.0;
  double box_offset[2] = {0.0, 0.0};  // lower corner [x, z]
  double box_edges[2] = {0.0, 0.0};   // [width, height]
  std::vector<double> x, z, vx, vz, omega;
  std::vector<std::int32_t> id;
};

// Step, time and box of a frame: all the XDMF sidecar needs besides the layout.
struct FrameHeader {
  std::int64_t step = 0;
  double time = 0.0;
  double box_offset[2] = {0.0, 0.0};
  double box_edges[2] = {0.0, 0.0};

  // The headers of `rows` frames from the H5MD columns (offset and edges: [x, z] per row).
  static std::vector<FrameHeader> from_columns(std::size_t rows, const std::int64_t* step,
                                               const double* time, const double* offset,
                                               const double* edges);
};

class H5mdTrajectory {
 public:
  // Opens and checks the file (read only); throws TrajectoryError.
  explicit H5mdTrajectory(const std::string& path);
  ~H5mdTrajectory();
  H5mdTrajectory(const H5mdTrajectory&) = delete;
  H5mdTrajectory& operator=(const H5mdTrajectory&) = delete;

  const std::string& path() const;
  std::size_t disks() const;
  std::int64_t frames() const;
  // Time-independent columns (written with the first frame; empty when the file has no frame).
  const std::vector<double>& radius() const;
  const std::vector<double>& mass() const;
  const std::vector<std::int32_t>& species() const;
  const std::vector<std::uint8_t>& tracer() const;
  // Frame k (0 <= k < frames()); throws TrajectoryError.
  TrajectoryFrame frame(std::int64_t k) const;
  std::vector<FrameHeader> headers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vibrodem
