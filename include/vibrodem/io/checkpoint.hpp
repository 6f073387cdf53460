// Checkpoint: the complete state of a run in one HDF5 file, from which a resumed run is bitwise identical.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "vibrodem/engine/engine_state.hpp"
#include "vibrodem/scene.hpp"

namespace vibrodem {

// Format version written to the root attribute vibrodem_checkpoint_version. Raise it when
// the layout changes; read_checkpoint refuses any other version.
// 2: the observers keep the per-period series (series.*) and the slip totals.
constexpr std::int64_t kCheckpointVersion = 2;

// Rows of one observable series of the H5MD file when the checkpoint was taken.
struct SeriesRows {
  std::string name;  // as given to H5mdWriter::write_observable ("tracers/variance")
  std::int64_t rows = 0;
};

// The run driver's counters.
struct RunCounters {
  std::int64_t total_steps = 0;          // the end the run was heading for
  std::int64_t frames_written = 0;       // frames in the H5MD file (position rows)
  std::int64_t next_frame_step = 0;
  std::int64_t last_frame_step = -1;
  std::string output;                    // the run's H5MD file ("" = none)
  std::vector<SeriesRows> observable_rows;
  double wall_seconds = 0.0;             // time stepping so far, all segments together
  std::int64_t segments = 1;             // 1 + how many times the run was resumed
};

struct Checkpoint {
  // The scene as given: re-parsed with parse_scene(text, source, overrides) on resume.
  std::string scene_text, scene_source;
  std::vector<std::string> overrides;    // "key=value", in order
  EngineState engine;
  StateRecord observers;                 // ObserverSet::save_state
  RunCounters run;
};

// Writes path atomically: the file is written as path + ".tmp", fsync'ed and renamed over
// path (then the directory is fsync'ed), so a crash while writing leaves the previous
// checkpoint intact. Every numeric dataset carries an FNV-1a checksum of its bytes.
// Throws CheckpointError. (version: only tests write anything but kCheckpointVersion.)
void write_checkpoint(const std::string& path, const Checkpoint& c,
                      std::int64_t version = kCheckpointVersion);

// Reads and validates a checkpoint: refuses (CheckpointError naming the file and the
// problem) a missing, truncated or corrupt file, an HDF5 file that is not a vibrodem
// checkpoint, another format version, and any dataset that is missing or has the wrong
// type, shape or checksum. Never reads past what it checked.
Checkpoint read_checkpoint(const std::string& path);

// The disks of a saved engine, in storage order, for Simulation(scene, disks, threads)
// before load_state (which then overwrites every column).
std::vector<DiskSpec> disks_of(const EngineState& state);

}  // namespace vibrodem
