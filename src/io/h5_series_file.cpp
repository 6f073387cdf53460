// SeriesFile: groups, attributes, datasets and series of an HDF5 file (src/io/h5_series_file.hpp).
#include "h5_series_file.hpp"

#include "vibrodem/io/output_path.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace vibrodem::hdf5 {

void SeriesFile::fail(const std::string& what) const {
  std::string detail = error_detail(Detail::kWithFunction);
  // Issue 13: a failed system call is reported by its cause alone ("No space left on device").
  const std::string cause = io::cause_of_hdf5_error(detail);
  if (!cause.empty()) throw io::WriteError(path + ": cannot write the H5MD file: " + cause + " (" + what + ")");
  std::string msg = path + ": " + what;
  if (!detail.empty()) msg += ": " + detail;
  throw std::runtime_error(msg);
}

Hid SeriesFile::plist(hid_t cls, const std::string& what) const {
  return Hid(check(H5Pcreate(cls), what + ": property list"), H5Pclose);
}

Hid SeriesFile::make_group(hid_t parent, const std::string& name, const std::string& full) const {
  Hid lcpl = plist(H5P_LINK_CREATE, full);
  check(H5Pset_create_intermediate_group(lcpl.get(), 1), full + ": link property");
  return Hid(check(H5Gcreate2(parent, name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                   "cannot create group " + full),
             H5Gclose);
}

void SeriesFile::attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                  bool scalar, const std::string& where) const {
  const std::string what = "attribute " + where + "/" + name;
  Hid type = hdf5::string_type();
  check(type.get(), what + ": string type");
  hsize_t dims[1] = {values.size()};
  Hid space(check(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, nullptr),
                  what + ": dataspace"),
            H5Sclose);
  Hid attr(check(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                            H5P_DEFAULT),
                 "cannot create " + what),
           H5Aclose);
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  check(H5Awrite(attr.get(), type.get(), ptrs.data()), "cannot write " + what);
}

void SeriesFile::attr_string(hid_t obj, const std::string& name, const std::string& value,
                 const std::string& where) const {
  attr_strings(obj, name, {value}, true, where);
}

void SeriesFile::attr_numeric(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                  const void* data, hsize_t count, bool force_array,
                  const std::string& where) const {
  const std::string what = "attribute " + where + "/" + name;
  hsize_t dims[1] = {count};
  Hid space(check(count == 1 && !force_array ? H5Screate(H5S_SCALAR)
                                             : H5Screate_simple(1, dims, nullptr),
                  what + ": dataspace"),
            H5Sclose);
  Hid attr(check(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                            H5P_DEFAULT),
                 "cannot create " + what),
           H5Aclose);
  check(H5Awrite(attr.get(), mem_type, data), "cannot write " + what);
}

void SeriesFile::attr_double(hid_t obj, const std::string& name, double v, const std::string& where) const {
  attr_numeric(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, 1, false, where);
}

void SeriesFile::attr_int64(hid_t obj, const std::string& name, std::int64_t v,
                const std::string& where) const {
  attr_numeric(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, 1, false, where);
}

void SeriesFile::string_dataset(hid_t parent, const std::string& name, const std::string& value,
                    const std::string& where) const {
  const std::string what = "dataset " + where + "/" + name;
  Hid type = hdf5::string_type();
  check(type.get(), what + ": string type");
  Hid space(check(H5Screate(H5S_SCALAR), what + ": dataspace"), H5Sclose);
  Hid ds(check(H5Dcreate2(parent, name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                          H5P_DEFAULT, H5P_DEFAULT),
               "cannot create " + what),
         H5Dclose);
  const char* ptr = value.c_str();
  check(H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &ptr),
        "cannot write " + what);
}

void SeriesFile::fixed_dataset(hid_t parent, const std::string& name, hid_t file_type, hid_t mem_type,
                   const void* data, hsize_t count, const std::string& where) const {
  const std::string what = "dataset " + where + "/" + name;
  hsize_t dims[1] = {count};
  Hid space(check(H5Screate_simple(1, dims, nullptr), what + ": dataspace"), H5Sclose);
  Hid ds(check(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                          H5P_DEFAULT, H5P_DEFAULT),
               "cannot create " + what),
         H5Dclose);
  check(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
        "cannot write " + what);
}

Hid SeriesFile::extensible_dataset(hid_t parent, const std::string& name, hid_t file_type,
                       const std::vector<hsize_t>& row_dims, hsize_t max_frames,
                       const std::string& what) const {
  const int rank = static_cast<int>(row_dims.size()) + 1;
  std::vector<hsize_t> dims(rank, 0), max_dims(rank, H5S_UNLIMITED), chunk(rank, 1);
  std::size_t element_bytes = H5Tget_size(file_type);
  for (std::size_t d = 0; d < row_dims.size(); ++d) {
    dims[d + 1] = max_dims[d + 1] = chunk[d + 1] = row_dims[d];
  }
  // When one frame is larger than a chunk, split the leading row axis (the disks).
  std::size_t row_bytes = element_bytes;
  for (hsize_t r : row_dims) row_bytes *= r;
  if (row_bytes > kChunkBytes && !row_dims.empty()) {
    std::size_t tail_bytes = row_bytes / row_dims[0];
    chunk[1] = std::max<hsize_t>(1, std::min<hsize_t>(row_dims[0], kChunkBytes / tail_bytes));
    row_bytes = tail_bytes * chunk[1];
  }
  chunk[0] = std::clamp<hsize_t>(kChunkBytes / row_bytes, 1, max_frames);

  Hid space(check(H5Screate_simple(rank, dims.data(), max_dims.data()), what + ": dataspace"),
            H5Sclose);
  Hid dcpl = plist(H5P_DATASET_CREATE, what);
  check(H5Pset_chunk(dcpl.get(), rank, chunk.data()), what + ": chunk layout");
  if (compression_level > 0) {
    check(H5Pset_shuffle(dcpl.get()), what + ": shuffle filter");
    check(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(compression_level)),
          what + ": deflate filter");
  }
  return Hid(check(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                              dcpl.get(), H5P_DEFAULT),
                   "cannot create " + what),
             H5Dclose);
}

Series SeriesFile::make_series(hid_t parent, const std::string& name, const std::string& full,
                   hid_t file_type, hid_t mem_type, std::vector<hsize_t> row_dims,
                   hsize_t max_frames) const {
  Series s;
  s.name = full;
  s.row_dims = std::move(row_dims);
  s.mem_type = mem_type;
  s.group = make_group(parent, name, full);
  s.step = extensible_dataset(s.group.get(), "step", H5T_STD_I64LE, {}, kMaxChunkFramesScalar,
                              "dataset " + full + "/step");
  s.time = extensible_dataset(s.group.get(), "time", H5T_IEEE_F64LE, {}, kMaxChunkFramesScalar,
                              "dataset " + full + "/time");
  s.value = extensible_dataset(s.group.get(), "value", file_type, s.row_dims, max_frames,
                               "dataset " + full + "/value");
  return s;
}

void SeriesFile::append_rows(const Series& s, hid_t ds, hid_t mem_type, const std::vector<hsize_t>& row,
                 const void* data, hsize_t rows, const std::string& what) const {
  const int rank = static_cast<int>(row.size()) + 1;
  std::vector<hsize_t> dims(rank), start(rank, 0), count(rank);
  dims[0] = s.count + rows;
  start[0] = s.count;
  count[0] = rows;
  for (std::size_t d = 0; d < row.size(); ++d) dims[d + 1] = count[d + 1] = row[d];
  check(H5Dset_extent(ds, dims.data()), "cannot extend " + what);
  Hid file_space(check(H5Dget_space(ds), what + ": dataspace"), H5Sclose);
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr,
                            count.data(), nullptr),
        what + ": selection");
  Hid mem_space(check(H5Screate_simple(rank, count.data(), nullptr), what + ": dataspace"),
                H5Sclose);
  check(H5Dwrite(ds, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data),
        "cannot write " + what);
}

void SeriesFile::append(Series& s, const std::int64_t* steps, const double* times, const void* values,
            hsize_t rows) const {
  append_rows(s, s.step.get(), H5T_NATIVE_INT64, {}, steps, rows, "dataset " + s.name + "/step");
  append_rows(s, s.time.get(), H5T_NATIVE_DOUBLE, {}, times, rows, "dataset " + s.name + "/time");
  append_rows(s, s.value.get(), s.mem_type, s.row_dims, values, rows,
              "dataset " + s.name + "/value");
  s.count += rows;
}

Hid SeriesFile::open_group(hid_t parent, const std::string& name, const std::string& full) const {
  if (check(H5Lexists(parent, name.c_str(), H5P_DEFAULT), "cannot look up " + full) <= 0)
    throw std::runtime_error(path + ": cannot continue this file: it has no " + full);
  return Hid(check(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open group " + full),
             H5Gclose);
}

std::string SeriesFile::read_string(hid_t parent, const std::string& name, const std::string& full) const {
  Hid ds(check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open dataset " + full),
         H5Dclose);
  Hid type = hdf5::string_type();
  char* p = nullptr;
  check(H5Dread(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), "cannot read " + full);
  std::string out = p ? p : "";
  H5free_memory(p);
  return out;
}

Series SeriesFile::open_series(hid_t parent, const std::string& name, const std::string& full,
                   hid_t mem_type) const {
  Series s;
  s.name = full;
  s.mem_type = mem_type;
  s.group = Hid(check(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open group " + full),
                H5Gclose);
  s.step = Hid(check(H5Dopen2(s.group.get(), "step", H5P_DEFAULT), "cannot open " + full + "/step"),
               H5Dclose);
  s.time = Hid(check(H5Dopen2(s.group.get(), "time", H5P_DEFAULT), "cannot open " + full + "/time"),
               H5Dclose);
  s.value = Hid(check(H5Dopen2(s.group.get(), "value", H5P_DEFAULT), "cannot open " + full + "/value"),
                H5Dclose);
  Hid space(check(H5Dget_space(s.value.get()), full + "/value: dataspace"), H5Sclose);
  const int rank = check(H5Sget_simple_extent_ndims(space.get()), full + "/value: rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 1)), 0);
  check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), full + "/value: extent");
  s.count = dims[0];
  s.row_dims.assign(dims.begin() + 1, dims.end());
  return s;
}

void SeriesFile::truncate(Series& s, hsize_t rows) const {
  if (s.count < rows)
    throw std::runtime_error(path + ": cannot continue this file: " + s.name + " has " +
                             std::to_string(s.count) + " rows, the checkpoint expects " +
                             std::to_string(rows));
  const auto cut = [&](hid_t ds, const std::vector<hsize_t>& row, const std::string& what) {
    std::vector<hsize_t> dims(row.size() + 1);
    dims[0] = rows;
    std::copy(row.begin(), row.end(), dims.begin() + 1);
    check(H5Dset_extent(ds, dims.data()), "cannot shrink " + what);
  };
  cut(s.step.get(), {}, s.name + "/step");
  cut(s.time.get(), {}, s.name + "/time");
  cut(s.value.get(), s.row_dims, s.name + "/value");
  s.count = rows;
}

}  // namespace vibrodem::hdf5
