// H5mdWriter: the H5MD 1.1 layout of a trajectory: the particle series of /particles/all, with
// /h5md + /parameters (h5md_parameters.cpp) and /observables (h5md_observables.cpp) beside them.
#include "vibrodem/io/h5md_writer.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <utility>

#include "h5_series_file.hpp"
#include "h5md_observables.hpp"
#include "h5md_parameters.hpp"
#include "hdf5_support.hpp"
#include "vibrodem/io/output_path.hpp"
#include "vibrodem/io/xdmf.hpp"

namespace vibrodem {

using hdf5::ErrorSilencer;
using hdf5::Hid;
using hdf5::kMaxChunkFramesParticles;
using hdf5::kMaxChunkFramesScalar;
using hdf5::Series;

struct H5mdWriter::Impl : hdf5::SeriesFile {
  H5mdOptions opt;
  std::size_t n = 0;
  std::int64_t frames = 0;
  bool static_written = false;

  Hid particles_group;
  Series edges, offset, position, velocity, angular_velocity, id;
  hdf5::H5mdObservables observables;

  std::vector<double> buf2;  // one frame of 2-vectors, interleaved
  std::vector<std::int32_t> ids;
  std::unique_ptr<XdmfSidecar> sidecar;  // FILE.xdmf (output.xdmf)
  std::size_t sidecar_frames = 0;         // frames named by the sidecar on disk
  std::chrono::steady_clock::time_point next_sidecar{};

  Impl(const std::string& file_path, std::size_t disks);
  void open_file(bool create);
  void create_particles();
  void reopen_particles(std::int64_t keep_frames);
  std::vector<FrameHeader> read_headers(hsize_t rows) const;
  void write_static(const Snapshot& s);
  void check_column(std::size_t size, const char* column, const Snapshot& s) const;
  void write_frame(const Snapshot& s);
  void flush();
  void write_sidecar(bool now);
  void close() noexcept;
};

H5mdWriter::Impl::Impl(const std::string& file_path, std::size_t disks) : n(disks) {
  path = file_path;
  if (n == 0) throw std::runtime_error(path + ": an H5MD file needs at least one disk");
  buf2.resize(2 * n);
  ids.resize(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<std::int32_t>(i);
}

// Objects in the oldest format that holds them (readable by HDF5 1.8 and later); the
// version-0 superblock has no "open for writing" flag, so a crashed run stays readable.
void H5mdWriter::Impl::open_file(bool create) {
  Hid fapl = plist(H5P_FILE_ACCESS, "file access");
  check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_EARLIEST, H5F_LIBVER_V18), "file format bounds");
  const hid_t f = create ? H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get())
                         : H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get());
  if (f < 0) fail(create ? "cannot create the H5MD file" : "cannot open the H5MD file to continue it");
  file = Hid(f, H5Fclose);
}

void H5mdWriter::Impl::create_particles() {
  particles_group = make_group(file.get(), "particles/all", "/particles/all");
  const hid_t all = particles_group.get();
  Hid box = make_group(all, "box", "/particles/all/box");
  const int dimension = 2;
  attr_numeric(box.get(), "dimension", H5T_STD_I32LE, H5T_NATIVE_INT, &dimension, 1, false,
               "/particles/all/box");
  attr_strings(box.get(), "boundary", {"none", "none"}, false, "/particles/all/box");
  // edges = [width, z_lid - z_bottom]; offset = lower corner [-width/2, z_bottom]. H5MD has
  // no moving box; offset is a vibrodem extension element so the shaken box is recorded.
  edges = make_series(box.get(), "edges", "/particles/all/box/edges", H5T_IEEE_F64LE,
                      H5T_NATIVE_DOUBLE, {2}, kMaxChunkFramesScalar);
  offset = make_series(box.get(), "offset", "/particles/all/box/offset", H5T_IEEE_F64LE,
                       H5T_NATIVE_DOUBLE, {2}, kMaxChunkFramesScalar);
  position = make_series(all, "position", "/particles/all/position", H5T_IEEE_F64LE,
                         H5T_NATIVE_DOUBLE, {n, 2}, kMaxChunkFramesParticles);
  velocity = make_series(all, "velocity", "/particles/all/velocity", H5T_IEEE_F64LE,
                         H5T_NATIVE_DOUBLE, {n, 2}, kMaxChunkFramesParticles);
  angular_velocity = make_series(all, "angular_velocity", "/particles/all/angular_velocity",
                                 H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, kMaxChunkFramesParticles);
  id = make_series(all, "id", "/particles/all/id", H5T_STD_I32LE, H5T_NATIVE_INT32, {n},
                   kMaxChunkFramesParticles);
}

// The particle series of a file being continued, cut back to keep_frames frames.
void H5mdWriter::Impl::reopen_particles(std::int64_t keep_frames) {
  particles_group = open_group(file.get(), "particles", "/particles");
  particles_group = open_group(particles_group.get(), "all", "/particles/all");
  const hid_t all = particles_group.get();
  Hid box = open_group(all, "box", "/particles/all/box");
  edges = open_series(box.get(), "edges", "/particles/all/box/edges", H5T_NATIVE_DOUBLE);
  offset = open_series(box.get(), "offset", "/particles/all/box/offset", H5T_NATIVE_DOUBLE);
  position = open_series(all, "position", "/particles/all/position", H5T_NATIVE_DOUBLE);
  velocity = open_series(all, "velocity", "/particles/all/velocity", H5T_NATIVE_DOUBLE);
  angular_velocity = open_series(all, "angular_velocity", "/particles/all/angular_velocity",
                                 H5T_NATIVE_DOUBLE);
  id = open_series(all, "id", "/particles/all/id", H5T_NATIVE_INT32);
  if (position.row_dims.size() != 2 || position.row_dims[0] != n)
    throw std::runtime_error(path + ": cannot continue this file: it does not hold " +
                             std::to_string(n) + " disks");
  const auto keep = static_cast<hsize_t>(keep_frames);
  for (Series* s : {&edges, &offset, &position, &velocity, &angular_velocity, &id})
    if (s->count < keep) truncate(*s, keep);  // throws: the file holds fewer frames
  // The sidecar is cut back first: it never names a frame the file does not hold.
  if (sidecar) {
    sidecar->assign(read_headers(keep));
    write_sidecar(true);
  }
  for (Series* s : {&edges, &offset, &position, &velocity, &angular_velocity, &id}) truncate(*s, keep);
  frames = keep_frames;
  static_written = check(H5Lexists(all, "species", H5P_DEFAULT), "cannot look up species") > 0;
}

// Step, time and box of the first `rows` frames (for the sidecar of a continued file).
std::vector<FrameHeader> H5mdWriter::Impl::read_headers(hsize_t rows) const {
  if (rows == 0) return {};
  std::vector<std::int64_t> step(rows);
  std::vector<double> time(rows), off(2 * rows), edg(2 * rows);
  const auto read = [&](const Hid& ds, hid_t mem_type, hsize_t width, void* data, const std::string& what) {
    Hid space(check(H5Dget_space(ds.get()), what + ": dataspace"), H5Sclose);
    const hsize_t start[2] = {0, 0}, count[2] = {rows, width};
    const int rank = width == 0 ? 1 : 2;
    check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), what + ": selection");
    Hid mem(check(H5Screate_simple(rank, count, nullptr), what + ": dataspace"), H5Sclose);
    check(H5Dread(ds.get(), mem_type, mem.get(), space.get(), H5P_DEFAULT, data), "cannot read " + what);
  };
  read(position.step, H5T_NATIVE_INT64, 0, step.data(), "dataset /particles/all/position/step");
  read(position.time, H5T_NATIVE_DOUBLE, 0, time.data(), "dataset /particles/all/position/time");
  read(offset.value, H5T_NATIVE_DOUBLE, 2, off.data(), "dataset /particles/all/box/offset/value");
  read(edges.value, H5T_NATIVE_DOUBLE, 2, edg.data(), "dataset /particles/all/box/edges/value");
  return FrameHeader::from_columns(rows, step.data(), time.data(), off.data(), edg.data());
}

// species, radius, mass and tracer: time-independent, taken from the first frame.
void H5mdWriter::Impl::write_static(const Snapshot& s) {
  const hid_t all = particles_group.get();
  const std::string where = "/particles/all";
  std::vector<double> radii = s.radius;
  std::sort(radii.begin(), radii.end());
  radii.erase(std::unique(radii.begin(), radii.end()), radii.end());
  std::vector<std::int32_t> species(n);
  for (std::size_t i = 0; i < n; ++i) {
    species[i] = static_cast<std::int32_t>(
        std::lower_bound(radii.begin(), radii.end(), s.radius[i]) - radii.begin());
  }
  fixed_dataset(all, "species", H5T_STD_I32LE, H5T_NATIVE_INT32, species.data(), n, where);
  fixed_dataset(all, "radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.radius.data(), n, where);
  fixed_dataset(all, "mass", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.mass.data(), n, where);
  std::vector<std::uint8_t> tracer(n);
  for (std::size_t i = 0; i < n; ++i) tracer[i] = s.flags[i] & 1u;
  fixed_dataset(all, "tracer", H5T_STD_U8LE, H5T_NATIVE_UINT8, tracer.data(), n, where);
  static_written = true;
}

void H5mdWriter::Impl::check_column(std::size_t size, const char* column, const Snapshot& s) const {
  if (size != n) {
    throw std::runtime_error(path + ": snapshot at step " + std::to_string(s.step) + " has " +
                             std::to_string(size) + " entries in column " + column +
                             ", the file holds " + std::to_string(n) + " disks");
  }
}

void H5mdWriter::Impl::write_frame(const Snapshot& s) {
  check_column(s.x.size(), "x", s);
  check_column(s.z.size(), "z", s);
  check_column(s.vx.size(), "vx", s);
  check_column(s.vz.size(), "vz", s);
  check_column(s.omega.size(), "omega", s);
  check_column(s.radius.size(), "radius", s);
  check_column(s.mass.size(), "mass", s);
  check_column(s.flags.size(), "flags", s);
  if (!static_written) write_static(s);

  const std::int64_t step = s.step;
  const double time = s.time;
  const double box_edges[2] = {s.box_width, s.z_lid - s.z_bottom};
  const double box_offset[2] = {-0.5 * s.box_width, s.z_bottom};
  append(edges, &step, &time, box_edges, 1);
  append(offset, &step, &time, box_offset, 1);
  for (std::size_t i = 0; i < n; ++i) {
    buf2[2 * i] = s.x[i];
    buf2[2 * i + 1] = s.z[i];
  }
  append(position, &step, &time, buf2.data(), 1);
  for (std::size_t i = 0; i < n; ++i) {
    buf2[2 * i] = s.vx[i];
    buf2[2 * i + 1] = s.vz[i];
  }
  append(velocity, &step, &time, buf2.data(), 1);
  append(angular_velocity, &step, &time, s.omega.data(), 1);
  append(id, &step, &time, ids.data(), 1);
  ++frames;
  flush();
  // After the flush: the sidecar names only frames the file holds.
  if (sidecar) {
    FrameHeader h;
    h.step = step;
    h.time = time;
    h.box_offset[0] = box_offset[0];
    h.box_offset[1] = box_offset[1];
    h.box_edges[0] = box_edges[0];
    h.box_edges[1] = box_edges[1];
    sidecar->add(h);
    write_sidecar(false);
  }
}

// The sidecar is rewritten whole (tmp + rename), so rewriting it after every frame would cost
// O(frames^2): after a frame it is rewritten only once 50 times its last rewrite's duration
// has passed (at most 2 % of the run; a small file is rewritten after every frame), and always
// when the file is flushed (checkpoints), continued and closed. It never names a frame the
// file does not hold; after a SIGKILL it may name fewer (`vibrodem export FILE.h5 --format
// xdmf` or the resume brings it up to date).
void H5mdWriter::Impl::write_sidecar(bool now) {
  if (!sidecar) return;
  const auto start = std::chrono::steady_clock::now();
  if (!now && start < next_sidecar) return;
  sidecar->write();
  const auto end = std::chrono::steady_clock::now();
  next_sidecar = end + 50 * (end - start);
  sidecar_frames = sidecar->frames();
}

void H5mdWriter::Impl::flush() {
  observables.write_pending(*this);
  check(H5Fflush(file.get(), H5F_SCOPE_LOCAL), "cannot flush the file");
}

// Closes every object, then the file (objects first, so nothing keeps the file open).
void H5mdWriter::Impl::close() noexcept {
  observables.close();
  for (Series* s : {&edges, &offset, &position, &velocity, &angular_velocity, &id}) {
    s->value.reset();
    s->time.reset();
    s->step.reset();
    s->group.reset();
  }
  particles_group.reset();
  file.reset();
}

H5mdWriter::H5mdWriter(const std::string& path, const Scene& scene, std::size_t n,
                       const H5mdOptions& opt) {
  ErrorSilencer silence;
  impl_ = std::make_unique<Impl>(path, n);
  Impl& w = *impl_;
  w.opt = opt;
  w.compression_level = opt.compression_level;
  if (opt.compression_level < 0 || opt.compression_level > 9) {
    throw std::runtime_error(path + ": compression level " +
                             std::to_string(opt.compression_level) + " not in 0..9");
  }
  if (scene.output.xdmf) {
    w.sidecar = std::make_unique<XdmfSidecar>(path, n);
    // Refused (io::OutputPathError) before the trajectory is touched, like the other outputs.
    io::check_output_path(w.sidecar->path(), "the XDMF sidecar of " + path + " (output.xdmf = false: none)");
  }
  w.open_file(true);
  try {
    hdf5::write_h5md_parameters(w, scene, n, opt.author);
    w.create_particles();
    w.observables.create(w);
    w.check(H5Fflush(w.file.get(), H5F_SCOPE_LOCAL), "cannot flush the file");
    w.write_sidecar(true);
  } catch (...) {
    w.close();
    throw;
  }
}

H5mdWriter::H5mdWriter(const std::string& path, Append, const Scene& scene, std::size_t n,
                       std::int64_t frames,
                       const std::vector<std::pair<std::string, std::int64_t>>& rows) {
  ErrorSilencer silence;
  impl_ = std::make_unique<Impl>(path, n);
  Impl& w = *impl_;
  if (scene.output.xdmf) {
    w.sidecar = std::make_unique<XdmfSidecar>(path, n);
    // Refused (io::OutputPathError) before the trajectory is touched, like the other outputs.
    io::check_output_path(w.sidecar->path(), "the XDMF sidecar of " + path + " (output.xdmf = false: none)");
  }
  w.open_file(false);
  try {
    hdf5::check_h5md_parameters(w, scene);
    w.reopen_particles(frames);
    w.observables.reopen(w, rows);
    w.check(H5Fflush(w.file.get(), H5F_SCOPE_LOCAL), "cannot flush the file");
  } catch (...) {
    w.close();
    throw;
  }
}

H5mdWriter::~H5mdWriter() {
  ErrorSilencer silence;
  try {
    impl_->observables.write_pending(*impl_);
  } catch (...) {
    // A destructor must not throw; what could not be written is lost.
  }
  try {
    if (impl_->sidecar && impl_->sidecar->frames() != impl_->sidecar_frames) impl_->write_sidecar(true);
  } catch (...) {
  }
  impl_->close();
}

void H5mdWriter::write_frame(const Snapshot& s) {
  ErrorSilencer silence;
  impl_->write_frame(s);
}

void H5mdWriter::write_observable(const std::string& name, std::int64_t step, double time,
                                  double value) {
  ErrorSilencer silence;
  impl_->observables.add(*impl_, name, step, time, &value, 1, false);
}

void H5mdWriter::write_observable_vector(const std::string& name, std::int64_t step, double time,
                                         const std::vector<double>& value) {
  ErrorSilencer silence;
  impl_->observables.add(*impl_, name, step, time, value.data(), value.size(), true);
}

void H5mdWriter::write_summary_value(const std::string& name, double value) {
  ErrorSilencer silence;
  impl_->observables.write_summary_value(*impl_, name, value);
}

void H5mdWriter::write_observables(const ObservableRows& rows) {
  for (const ObservableSample& s : rows.samples) write_observable(s.name, s.step, s.time, s.value);
  for (const ObservableVectorSample& v : rows.vectors) write_observable_vector(v.name, v.step, v.time, v.value);
  for (const SummaryValue& v : rows.summary) write_summary_value(v.name, v.value);
}

void H5mdWriter::flush() {
  ErrorSilencer silence;
  impl_->flush();
  if (impl_->sidecar && impl_->sidecar->frames() != impl_->sidecar_frames) impl_->write_sidecar(true);
}

std::int64_t H5mdWriter::frames_written() const { return impl_->frames; }

std::vector<std::pair<std::string, std::int64_t>> H5mdWriter::observable_rows() const {
  return impl_->observables.rows();
}

const std::string& H5mdWriter::path() const { return impl_->path; }

}  // namespace vibrodem
