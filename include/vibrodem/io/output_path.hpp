// Output paths checked before a run (folder exists and is writable, target regular or absent),
// atomic replacement that never renames over a non-regular file, and write errors named clearly.
#pragma once

#include <stdexcept>
#include <string>

namespace vibrodem::io {

// An output path refused before anything runs (exit code 2, like a bad scene).
class OutputPathError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A write that failed while running (disk full, I/O error): names the file and the cause.
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Why `path` cannot be read as a regular file, or "" when it can: "no such file", "symlink
// loop (...)", "not a regular file (a directory)", "cannot be read: Permission denied".
std::string input_problem(const std::string& path);

// Refuses an output path (OutputPathError "ROLE PATH: ...") unless its folder exists and is
// writable and the path is absent or a writable regular file. Symlinks are followed on
// purpose: a link to a regular file (or a dangling link in a writable folder) is written
// through, the link stays; a loop or a link to a device, FIFO or folder is refused.
// `role` names the path in messages, e.g. "checkpoint.file", "--summary".
void check_output_path(const std::string& path, const std::string& role);

// The file an atomic tmp + rename must replace: `path`, or the final target of a symlink
// (so the link stays a link). Throws OutputPathError unless that is a regular file or absent.
std::string replace_target(const std::string& path);

// The temporary file next to `target` for an atomic replace ("TARGET.tmp"); refuses
// (OutputPathError) when something that is not a regular file already has that name.
std::string temporary_for(const std::string& target);

// Writes `text` to `path` atomically (temporary file, fsync unless !sync, rename over the
// regular target). Throws WriteError "PATH: cannot write ...: CAUSE"; the old file, if any,
// stays as it was. Without the fsync a killed process still leaves the old or the new file.
void write_text_atomically(const std::string& path, const std::string& text, bool sync = true);

// The cause of a failed HDF5 write from its error-stack text ("errno = 28, ..."), as
// strerror gives it ("No space left on device"), or "" when the text names no errno.
std::string cause_of_hdf5_error(const std::string& detail);

// True once cause_of_hdf5_error has seen a failed HDF5 write in this process: HDF5 1.10 can
// crash closing such a file again at exit, so the command line then leaves at once
// (src/cli/write_error_exit.hpp).
bool hdf5_write_failed();

}  // namespace vibrodem::io
