// H5mdTrajectory: a vibrodem H5MD file read back frame by frame (include/vibrodem/io/h5md_reader.hpp).
#include "vibrodem/io/h5md_reader.hpp"

#include "hdf5_support.hpp"
#include "vibrodem/io/output_path.hpp"

namespace vibrodem {

using hdf5::ErrorSilencer;
using hdf5::Hid;

struct H5mdTrajectory::Impl {
  std::string path;
  Hid file;
  std::size_t n = 0;
  std::int64_t frames = 0;
  std::vector<double> radius, mass;
  std::vector<std::int32_t> species;
  std::vector<std::uint8_t> tracer;

  [[noreturn]] void refuse(const std::string& problem) const {
    throw TrajectoryError(path + ": not a usable vibrodem trajectory: " + problem);
  }

  bool exists(const std::string& name) const {
    return H5Lexists(file.get(), name.c_str(), H5P_DEFAULT) > 0 &&
           H5Oexists_by_name(file.get(), name.c_str(), H5P_DEFAULT) > 0;
  }

  Hid open_dataset(const std::string& name) const {
    // H5Lexists on a path needs every group on the way; check them one at a time.
    std::string prefix;
    std::size_t from = 1;
    while (true) {
      const std::size_t slash = name.find('/', from);
      prefix = name.substr(0, slash);
      if (!exists(prefix)) refuse("it has no " + prefix);
      if (slash == std::string::npos) break;
      from = slash + 1;
    }
    const hid_t ds = H5Dopen2(file.get(), name.c_str(), H5P_DEFAULT);
    if (ds < 0) refuse(name + " is not a dataset");
    return Hid(ds, H5Dclose);
  }

  std::vector<hsize_t> dims(const Hid& ds, const std::string& name) const {
    Hid space(H5Dget_space(ds.get()), H5Sclose);
    const int rank = space.get() < 0 ? -1 : H5Sget_simple_extent_ndims(space.get());
    if (rank < 0) refuse("cannot read the shape of " + name);
    std::vector<hsize_t> d(static_cast<std::size_t>(rank));
    if (rank > 0) H5Sget_simple_extent_dims(space.get(), d.data(), nullptr);
    return d;
  }

  void expect_shape(const std::string& name, const std::vector<hsize_t>& want) const {
    const std::vector<hsize_t> got = dims(open_dataset(name), name);
    const auto shape = [](const std::vector<hsize_t>& v) {
      std::string s = "(";
      for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
      return s + ")";
    };
    if (got != want) refuse(name + " has shape " + shape(got) + ", expected " + shape(want));
  }

  // Rows [first, first + rows) of a dataset whose first axis is frames (or the whole of a 1-D one).
  template <class T>
  std::vector<T> read(const std::string& name, hid_t mem_type, hsize_t first, hsize_t rows) const {
    Hid ds = open_dataset(name);
    std::vector<hsize_t> d = dims(ds, name);
    if (d.empty()) refuse(name + " is a scalar");
    std::size_t per_row = 1;
    for (std::size_t i = 1; i < d.size(); ++i) per_row *= d[i];
    std::vector<T> out(rows * per_row);
    if (rows == 0) return out;
    Hid space(H5Dget_space(ds.get()), H5Sclose);
    std::vector<hsize_t> start(d.size(), 0), count = d;
    start[0] = first;
    count[0] = rows;
    Hid mem(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), H5Sclose);
    if (H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0 ||
        H5Dread(ds.get(), mem_type, mem.get(), space.get(), H5P_DEFAULT, out.data()) < 0)
      refuse("cannot read " + name + ": " + hdf5::error_detail());
    return out;
  }
};

H5mdTrajectory::H5mdTrajectory(const std::string& path) : impl_(std::make_unique<Impl>()) {
  ErrorSilencer silence;
  Impl& t = *impl_;
  t.path = path;
  const std::string problem = io::input_problem(path);
  if (!problem.empty()) throw TrajectoryError(path + ": " + problem);
  if (H5Fis_hdf5(path.c_str()) <= 0) t.refuse("not an HDF5 file");
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) t.refuse("HDF5 cannot open it: " + hdf5::error_detail());
  t.file = Hid(f, H5Fclose);

  // Written by vibrodem: /h5md/creator carries name = "vibrodem".
  if (!t.exists("/h5md") || !t.exists("/h5md/creator"))
    t.refuse("no /h5md/creator group (an HDF5 file, but not an H5MD file written by vibrodem)");
  {
    Hid creator(H5Gopen2(t.file.get(), "/h5md/creator", H5P_DEFAULT), H5Gclose);
    std::string name;
    if (creator.get() >= 0 && H5Aexists(creator.get(), "name") > 0) {
      Hid attr(H5Aopen(creator.get(), "name", H5P_DEFAULT), H5Aclose);
      Hid type = hdf5::string_type();
      char* p = nullptr;
      if (attr.get() >= 0 && H5Aread(attr.get(), type.get(), &p) >= 0 && p != nullptr) {
        name = p;
        H5free_memory(p);
      }
    }
    if (name != "vibrodem")
      t.refuse("/h5md/creator/name is \"" + name + "\", not \"vibrodem\" (another program's H5MD file)");
  }
  const std::string pos = "/particles/all/position/value";
  const std::vector<hsize_t> d = t.dims(t.open_dataset(pos), pos);
  if (d.size() != 3 || d[2] != 2) t.refuse(pos + " is not [frames][disks][2]");
  t.frames = static_cast<std::int64_t>(d[0]);
  t.n = d[1];
  const hsize_t F = d[0], N = d[1];
  for (const char* s : {"position", "velocity"}) {
    const std::string base = std::string("/particles/all/") + s;
    t.expect_shape(base + "/value", {F, N, 2});
    t.expect_shape(base + "/step", {F});
    t.expect_shape(base + "/time", {F});
  }
  t.expect_shape("/particles/all/angular_velocity/value", {F, N});
  t.expect_shape("/particles/all/id/value", {F, N});
  t.expect_shape("/particles/all/box/offset/value", {F, 2});
  t.expect_shape("/particles/all/box/edges/value", {F, 2});
  if (F > 0) {
    for (const char* s : {"radius", "mass", "species", "tracer"})
      t.expect_shape(std::string("/particles/all/") + s, {N});
    t.radius = t.read<double>("/particles/all/radius", H5T_NATIVE_DOUBLE, 0, N);
    t.mass = t.read<double>("/particles/all/mass", H5T_NATIVE_DOUBLE, 0, N);
    t.species = t.read<std::int32_t>("/particles/all/species", H5T_NATIVE_INT32, 0, N);
    t.tracer = t.read<std::uint8_t>("/particles/all/tracer", H5T_NATIVE_UINT8, 0, N);
  }
}

H5mdTrajectory::~H5mdTrajectory() {
  ErrorSilencer silence;
  impl_.reset();
}

const std::string& H5mdTrajectory::path() const { return impl_->path; }
std::size_t H5mdTrajectory::disks() const { return impl_->n; }
std::int64_t H5mdTrajectory::frames() const { return impl_->frames; }
const std::vector<double>& H5mdTrajectory::radius() const { return impl_->radius; }
const std::vector<double>& H5mdTrajectory::mass() const { return impl_->mass; }
const std::vector<std::int32_t>& H5mdTrajectory::species() const { return impl_->species; }
const std::vector<std::uint8_t>& H5mdTrajectory::tracer() const { return impl_->tracer; }

TrajectoryFrame H5mdTrajectory::frame(std::int64_t k) const {
  ErrorSilencer silence;
  const Impl& t = *impl_;
  if (k < 0 || k >= t.frames)
    throw TrajectoryError(t.path + ": frame " + std::to_string(k) + " out of range (the file has " +
                          std::to_string(t.frames) + " frames)");
  const auto row = static_cast<hsize_t>(k);
  TrajectoryFrame f;
  f.step = t.read<std::int64_t>("/particles/all/position/step", H5T_NATIVE_INT64, row, 1)[0];
  f.time = t.read<double>("/particles/all/position/time", H5T_NATIVE_DOUBLE, row, 1)[0];
  const auto off = t.read<double>("/particles/all/box/offset/value", H5T_NATIVE_DOUBLE, row, 1);
  const auto edg = t.read<double>("/particles/all/box/edges/value", H5T_NATIVE_DOUBLE, row, 1);
  f.box_offset[0] = off[0];
  f.box_offset[1] = off[1];
  f.box_edges[0] = edg[0];
  f.box_edges[1] = edg[1];
  const auto pos = t.read<double>("/particles/all/position/value", H5T_NATIVE_DOUBLE, row, 1);
  const auto vel = t.read<double>("/particles/all/velocity/value", H5T_NATIVE_DOUBLE, row, 1);
  f.omega = t.read<double>("/particles/all/angular_velocity/value", H5T_NATIVE_DOUBLE, row, 1);
  f.id = t.read<std::int32_t>("/particles/all/id/value", H5T_NATIVE_INT32, row, 1);
  f.x.resize(t.n);
  f.z.resize(t.n);
  f.vx.resize(t.n);
  f.vz.resize(t.n);
  for (std::size_t i = 0; i < t.n; ++i) {
    f.x[i] = pos[2 * i];
    f.z[i] = pos[2 * i + 1];
    f.vx[i] = vel[2 * i];
    f.vz[i] = vel[2 * i + 1];
  }
  return f;
}

std::vector<FrameHeader> H5mdTrajectory::headers() const {
  ErrorSilencer silence;
  const Impl& t = *impl_;
  const auto F = static_cast<hsize_t>(t.frames);
  const auto step = t.read<std::int64_t>("/particles/all/position/step", H5T_NATIVE_INT64, 0, F);
  const auto time = t.read<double>("/particles/all/position/time", H5T_NATIVE_DOUBLE, 0, F);
  const auto off = t.read<double>("/particles/all/box/offset/value", H5T_NATIVE_DOUBLE, 0, F);
  const auto edg = t.read<double>("/particles/all/box/edges/value", H5T_NATIVE_DOUBLE, 0, F);
  return FrameHeader::from_columns(F, step.data(), time.data(), off.data(), edg.data());
}

std::vector<FrameHeader> FrameHeader::from_columns(std::size_t rows, const std::int64_t* step,
                                                   const double* time, const double* offset,
                                                   const double* edges) {
  std::vector<FrameHeader> out(rows);
  for (std::size_t k = 0; k < rows; ++k) {
    out[k].step = step[k];
    out[k].time = time[k];
    out[k].box_offset[0] = offset[2 * k];
    out[k].box_offset[1] = offset[2 * k + 1];
    out[k].box_edges[0] = edges[2 * k];
    out[k].box_edges[1] = edges[2 * k + 1];
  }
  return out;
}

}  // namespace vibrodem
