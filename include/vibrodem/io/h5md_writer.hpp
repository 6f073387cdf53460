// H5mdWriter: trajectory, observables and scene of a run in an H5MD 1.1 file (HDF5).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "vibrodem/observers/observable_rows.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/snapshot.hpp"

namespace vibrodem {

struct H5mdOptions {
  int compression_level = 0;  // 0 = none, 1-9 = deflate level of every chunked dataset
  std::string author = "vibrodem user";
};

// File layout (H5MD 1.1; F = frames, N = disks, S = samples of an observable):
//   h5md/                      +version = [1, 1]; author/ +name; creator/ +name, +version
//   particles/all/
//     box/                     +dimension = 2, +boundary = ["none", "none"]
//       edges/{step,time,value[F][2]}   [width, z_lid - z_bottom]
//       offset/{step,time,value[F][2]}  [-width/2, z_bottom]: lower corner (vibrodem extension;
//                                        the box moves with the drive)
//     position/{step,time,value[F][N][2]}  [x, z]
//     velocity/{step,time,value[F][N][2]}  [vx, vz]
//     angular_velocity/{step,time,value[F][N]}
//     id/{step,time,value[F][N]}           int32, = 0..N-1 (snapshots are ordered by id)
//     species[N] int32 (index of the disk's distinct radius, ascending), radius[N], mass[N],
//     tracer[N] uint8 (flags bit 0): time-independent, written with the first frame
//   observables/NAME/{step,time,value[S] or value[S][len]}
//   observables/summary/NAME   scalar double
//   parameters/                scene, overrides, source: scalar UTF-8 string datasets
//     vibrodem/                numeric attributes of the scene (box, drive, contact, wall, particles)
// step is int64 and time double in every time-dependent element; all of them are chunked
// and unlimited along the first axis.
//
// With scene.output.xdmf (the default) an XDMF sidecar FILE.xdmf (io/xdmf.hpp) is written
// beside FILE.h5 when the file is created, rewritten atomically after frames (after their
// flush; throttled to at most 2 % of the time, see write_sidecar), at every flush() and on
// close, and cut back with the file when a run is continued: it names only frames the file holds.
//
// Every method throws std::runtime_error naming the file and the object when HDF5 fails.
// write_frame ends with H5Fflush, so a run killed between frames leaves a readable file
// holding every frame written so far. Observable samples are buffered in memory and
// written with the next frame, flush() or destruction.
class H5mdWriter {
 public:
  // Creates (truncates) the file for n disks (n >= 1).
  H5mdWriter(const std::string& path, const Scene& scene, std::size_t n,
             const H5mdOptions& opt = {});
  // Reopens the H5MD file of a run to continue it (vibrodem resume, docs/long_runs.md):
  // checks that /parameters/scene and /parameters/overrides are the scene's and that the
  // file holds n disks, then cuts every time-dependent element back to `frames` frames and
  // each observable series to its rows in `rows` (0 rows for a series not listed), so what
  // was written after the checkpoint is replaced by the resumed run's output. New chunks
  // keep each dataset's existing filters. Throws std::runtime_error naming the file and
  // the mismatch.
  struct Append {};
  H5mdWriter(const std::string& path, Append, const Scene& scene, std::size_t n,
             std::int64_t frames, const std::vector<std::pair<std::string, std::int64_t>>& rows);
  ~H5mdWriter();  // writes what is buffered and closes; never throws

  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;
  H5mdWriter(H5mdWriter&&) = delete;
  H5mdWriter& operator=(H5mdWriter&&) = delete;

  // Appends one frame of every disk (s.size() must equal n), then flushes the file.
  void write_frame(const Snapshot& s);

  // Time series of a scalar observable: /observables/NAME/{step,time,value[S]}.
  // NAME may contain '/' (nested groups); it may not be "summary".
  void write_observable(const std::string& name, std::int64_t step, double time, double value);

  // Fixed-length vector per sample (e.g. a per-phase profile): value has shape (S, len);
  // len is set by the first sample and every later sample must match it.
  void write_observable_vector(const std::string& name, std::int64_t step, double time,
                               const std::vector<double>& value);

  // A final scalar: /observables/summary/NAME, a scalar double dataset (rewritten if repeated).
  void write_summary_value(const std::string& name, double value);

  // What the observers produced (ObserverSet::take_rows, finish_rows): every sample, then every
  // vector sample, then every summary value, as by the three calls above.
  void write_observables(const ObservableRows& rows);

  // Writes buffered observable samples and flushes the file.
  void flush();

  std::int64_t frames_written() const;
  // Rows of every observable series so far, buffered samples included (for checkpoints).
  std::vector<std::pair<std::string, std::int64_t>> observable_rows() const;
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vibrodem
