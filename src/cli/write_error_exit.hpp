// Leaving the process after a failed HDF5 write (issue 13): HDF5 1.10 can crash closing a file
// whose last flush failed (a full disk), so such a process exits at once, without HDF5's hook.
#pragma once

#include <cstdio>
#include <cstdlib>

#include "vibrodem/io/output_path.hpp"

namespace vibrodem::cli {

// Exits at once with `code` after flushing stdio, skipping HDF5's exit hook. For after a WriteError.
[[noreturn]] inline void exit_after_write_error(int code) {
  std::fflush(nullptr);
  std::_Exit(code);
}

// `code`, or (when an HDF5 write failed in this process, see io::hdf5_write_failed) an exit at
// once with it: HDF5 would try to close the failed file again at exit and crash.
inline int leave(int code) {
  if (io::hdf5_write_failed()) exit_after_write_error(code);
  return code;
}

}  // namespace vibrodem::cli
