// SeriesFile: the HDF5 objects of one file, created or reopened with messages that name the
// file and the object: groups, attributes, datasets and the extensible step/time/value series.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hdf5_support.hpp"

namespace vibrodem::hdf5 {

// Chunks stay below this size; a chunk holds at most this many frames (samples).
constexpr std::size_t kChunkBytes = 512 * 1024;
constexpr hsize_t kMaxChunkFramesParticles = 64;
constexpr hsize_t kMaxChunkFramesScalar = 1024;

// One time-dependent H5MD element: a group holding step[F], time[F] and value[F][row_dims...].
struct Series {
  std::string name;  // full path, for messages
  Hid group, step, time, value;
  std::vector<hsize_t> row_dims;
  hid_t mem_type = -1;
  hsize_t count = 0;
};

// Every method throws std::runtime_error "PATH: WHAT: innermost HDF5 error" on failure; a failed
// system call (disk full, I/O error) is an io::WriteError "PATH: cannot write the H5MD file: CAUSE (WHAT)".
struct SeriesFile {
  std::string path;
  int compression_level = 0;  // deflate level of new chunked datasets (0 = none)
  Hid file;

  [[noreturn]] void fail(const std::string& what) const;

  template <class T>
  T check(T status, const std::string& what) const {
    if (status < 0) fail(what);
    return status;
  }

  Hid plist(hid_t cls, const std::string& what) const;

  Hid make_group(hid_t parent, const std::string& name, const std::string& full) const;

  void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                    bool scalar, const std::string& where) const;

  void attr_string(hid_t obj, const std::string& name, const std::string& value,
                   const std::string& where) const;

  // Numeric attribute: scalar when count == 1 and !force_array, else a 1-D array.
  void attr_numeric(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                    const void* data, hsize_t count, bool force_array,
                    const std::string& where) const;

  void attr_double(hid_t obj, const std::string& name, double v, const std::string& where) const;

  void attr_int64(hid_t obj, const std::string& name, std::int64_t v,
                  const std::string& where) const;

  void string_dataset(hid_t parent, const std::string& name, const std::string& value,
                      const std::string& where) const;

  // A fixed-size 1-D dataset of n elements.
  void fixed_dataset(hid_t parent, const std::string& name, hid_t file_type, hid_t mem_type,
                     const void* data, hsize_t count, const std::string& where) const;

  // An empty dataset of shape (0, row_dims...), unlimited along the first axis, chunked so
  // that a chunk is at most kChunkBytes and max_frames frames.
  Hid extensible_dataset(hid_t parent, const std::string& name, hid_t file_type,
                         const std::vector<hsize_t>& row_dims, hsize_t max_frames,
                         const std::string& what) const;

  Series make_series(hid_t parent, const std::string& name, const std::string& full,
                     hid_t file_type, hid_t mem_type, std::vector<hsize_t> row_dims,
                     hsize_t max_frames) const;

  // Appends rows [count, count + rows) to one dataset of a series.
  void append_rows(const Series& s, hid_t ds, hid_t mem_type, const std::vector<hsize_t>& row,
                   const void* data, hsize_t rows, const std::string& what) const;

  void append(Series& s, const std::int64_t* steps, const double* times, const void* values,
              hsize_t rows) const;

  Hid open_group(hid_t parent, const std::string& name, const std::string& full) const;

  std::string read_string(hid_t parent, const std::string& name, const std::string& full) const;

  // An existing series: its datasets, row shape and number of rows.
  Series open_series(hid_t parent, const std::string& name, const std::string& full,
                     hid_t mem_type) const;

  // Cuts a series back to `rows` rows (it must have at least that many).
  void truncate(Series& s, hsize_t rows) const;
};

}  // namespace vibrodem::hdf5
