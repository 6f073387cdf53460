// `vibrodem sweep --status DIR`: what a sweep's output folder holds (done / running / failed /
// left) and when it should be done, from the cost model corrected by the finished points.
#pragma once

#include <string>

namespace vibrodem {

struct SweepStatusOptions {
  bool points = false;     // also a table of every point
  std::string cost_model;  // the cost model file ("": found as for the sweep)
};

// Prints the status of the sweep folder `dir` on stdout. Throws SweepError (exit 2) when dir is
// not a sweep output folder (no readable points.json).
void print_sweep_status(const std::string& dir, const SweepStatusOptions& options);

}  // namespace vibrodem
