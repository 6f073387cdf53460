// Checkpoint files: HDF5 C API, atomic replacement, and a reader that checks every object before trusting it.
#include "vibrodem/io/checkpoint.hpp"
#include "vibrodem/io/output_path.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <type_traits>

#include "hdf5_support.hpp"

#ifndef VIBRODEM_VERSION
#define VIBRODEM_VERSION "0.1.0"
#endif

// Layout (n = disks, P = pairs of the neighbour list):
//   /                        +vibrodem_checkpoint_version (int64), +format = "vibrodem checkpoint",
//                            +created_by (vibrodem version)
//   /scene/{text,source,overrides}   texts ("key=value" each for overrides); a text dataset is
//                            uint8 [bytes] of NUL-terminated strings
//   /engine/particles/COL    [n]: float64 columns, id int32, flags uint8, wall_xi_0..3
//   /engine/{xi_0,xi_1}      [P] float64; /engine/{stamp_0,stamp_1} [P] uint32
//   /engine/scalars          int64 [10]: step, rebuilds, rebuilds_since_resort, parity, tick,
//                            threads, disks, pair_count, pair_checksum, dt (IEEE bits)
//   /engine/integrator, /observers   a StateRecord each: reals/{names,offsets,values},
//                                    ints/{names,offsets,values}
//   /run/counters            int64 [6]: total_steps, frames_written, next_frame_step,
//                            last_frame_step, segments, wall_seconds (IEEE bits)
//   /run/output (text), /run/series_names (S texts), /run/series_rows [S] int64
// Every numeric dataset has +fnv1a64, the hash of its bytes as stored.

namespace vibrodem {

namespace fs = std::filesystem;

std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t seed) noexcept {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint64_t h = seed;
  for (std::size_t i = 0; i < bytes; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

std::vector<DiskSpec> disks_of(const EngineState& e) {
  const Particles& p = e.particles;
  std::vector<DiskSpec> disks(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    DiskSpec& d = disks[k];
    d.x = p.x[k];
    d.z = p.z[k];
    d.vx = p.vx[k];
    d.vz = p.vz[k];
    d.omega = p.omega[k];
    d.diameter = 2.0 * p.radius[k];
    d.tracer = (p.flags[k] & kTracer) != 0;
  }
  return disks;
}

double StateRecord::real(const std::string& key) const {
  const auto& v = real_array(key);
  if (v.size() != 1) throw CheckpointError("state value " + key + " is not a scalar");
  return v[0];
}

std::int64_t StateRecord::integer(const std::string& key) const {
  const auto& v = int_array(key);
  if (v.size() != 1) throw CheckpointError("state value " + key + " is not a scalar");
  return v[0];
}

const std::vector<double>& StateRecord::real_array(const std::string& key) const {
  const auto it = reals.find(key);
  if (it == reals.end()) throw CheckpointError("state value " + key + " is missing");
  return it->second;
}

const std::vector<std::int64_t>& StateRecord::int_array(const std::string& key) const {
  const auto it = ints.find(key);
  if (it == ints.end()) throw CheckpointError("state value " + key + " is missing");
  return it->second;
}

bool StateRecord::identical(const StateRecord& o) const {
  if (ints != o.ints || reals.size() != o.reals.size()) return false;
  for (auto a = reals.begin(), b = o.reals.begin(); a != reals.end(); ++a, ++b) {
    if (a->first != b->first || a->second.size() != b->second.size()) return false;
    if (!a->second.empty() &&
        std::memcmp(a->second.data(), b->second.data(), a->second.size() * sizeof(double)) != 0)
      return false;
  }
  return true;
}

namespace {

using hdf5::H5Type;
using hdf5::Hid;
using hdf5::string_type;

std::string hdf5_detail() { return hdf5::error_detail(hdf5::Detail::kDescription); }

// ---------------------------------------------------------------------------------------
class Writer {
 public:
  explicit Writer(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what) const {
    const std::string d = hdf5_detail();
    const std::string cause = io::cause_of_hdf5_error(d);  // issue 13: "No space left on device"
    if (!cause.empty()) throw CheckpointError(path_ + ": cannot write checkpoint: " + cause + " (" + what + ")");
    throw CheckpointError(path_ + ": cannot write checkpoint: " + what + (d.empty() ? "" : ": " + d));
  }
  hid_t check(hid_t id, const std::string& what) const {
    if (id < 0) fail(what);
    return id;
  }

  void create() {
    Hid fapl(check(H5Pcreate(H5P_FILE_ACCESS), "property list"), H5Pclose);
    check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_EARLIEST, H5F_LIBVER_V18), "format bounds");
    file_ = Hid(check(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), "create"),
                H5Fclose);
  }
  void close() {
    // Issue 13: closed once, whatever happens; a second H5Fclose after a failed one (a full
    // disk) crashes HDF5 1.10.
    const hid_t f = file_.get();
    file_.release();
    if (f >= 0 && H5Fclose(f) < 0) fail("close");
  }
  hid_t root() const { return file_.get(); }

  Hid group(hid_t parent, const std::string& name) const {
    return Hid(check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     "group " + name),
               H5Gclose);
  }

  template <class T>
  void attr(hid_t obj, const std::string& name, T v) const {
    Hid space(check(H5Screate(H5S_SCALAR), name), H5Sclose);
    Hid a(check(H5Acreate2(obj, name.c_str(), H5Type<T>::file(), space.get(), H5P_DEFAULT,
                           H5P_DEFAULT),
                "attribute " + name),
          H5Aclose);
    if (H5Awrite(a.get(), H5Type<T>::mem(), &v) < 0) fail("attribute " + name);
  }

  void attr_string(hid_t obj, const std::string& name, const std::string& v) const {
    Hid type = string_type();
    Hid space(check(H5Screate(H5S_SCALAR), name), H5Sclose);
    Hid a(check(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                "attribute " + name),
          H5Aclose);
    const char* p = v.c_str();
    if (H5Awrite(a.get(), type.get(), &p) < 0) fail("attribute " + name);
  }

  template <class T>
  void column(hid_t parent, const std::string& name, const std::vector<T>& v) const {
    hsize_t dims[1] = {v.size()};
    Hid space(check(H5Screate_simple(1, dims, nullptr), name), H5Sclose);
    Hid ds(check(H5Dcreate2(parent, name.c_str(), H5Type<T>::file(), space.get(), H5P_DEFAULT,
                            H5P_DEFAULT, H5P_DEFAULT),
                 "dataset " + name),
           H5Dclose);
    if (!v.empty() && H5Dwrite(ds.get(), H5Type<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      fail("dataset " + name);
    attr<std::uint64_t>(ds.get(), "fnv1a64", fnv1a64(v.data(), v.size() * sizeof(T)));
  }

  // Strings as one uint8 column of NUL-terminated texts: read back through the same
  // checked path as numbers (no variable-length heap for a corrupt file to point anywhere).
  void strings(hid_t parent, const std::string& name, const std::vector<std::string>& v) const {
    std::vector<std::uint8_t> bytes;
    for (const auto& text : v) {
      bytes.insert(bytes.end(), text.begin(), text.end());
      bytes.push_back(0);
    }
    column(parent, name, bytes);
  }

  void record(hid_t parent, const std::string& name, const StateRecord& r) const {
    Hid g = group(parent, name);
    {
      Hid reals = group(g.get(), "reals");
      std::vector<std::string> names;
      std::vector<std::int64_t> offsets{0};
      std::vector<double> values;
      for (const auto& [k, v] : r.reals) {
        names.push_back(k);
        values.insert(values.end(), v.begin(), v.end());
        offsets.push_back(static_cast<std::int64_t>(values.size()));
      }
      strings(reals.get(), "names", names);
      column(reals.get(), "offsets", offsets);
      column(reals.get(), "values", values);
    }
    Hid ints = group(g.get(), "ints");
    std::vector<std::string> names;
    std::vector<std::int64_t> offsets{0};
    std::vector<std::int64_t> values;
    for (const auto& [k, v] : r.ints) {
      names.push_back(k);
      values.insert(values.end(), v.begin(), v.end());
      offsets.push_back(static_cast<std::int64_t>(values.size()));
    }
    strings(ints.get(), "names", names);
    column(ints.get(), "offsets", offsets);
    column(ints.get(), "values", values);
  }

 private:
  std::string path_;
  Hid file_;
};

void fsync_path(const std::string& path, bool directory, const std::string& what) {
  const int fd = open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) throw CheckpointError(what + ": cannot open for fsync: " + std::strerror(errno));
  const int rc = fsync(fd);
  const int err = errno;
  close(fd);
  if (rc != 0 && !directory) throw CheckpointError(what + ": fsync failed: " + std::strerror(err));
}

// ---------------------------------------------------------------------------------------
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw CheckpointError(path_ + ": not a usable vibrodem checkpoint: " + what);
  }

  void open() {
    // Issue 13: missing, a symlink loop, not a regular file or unreadable, each said as such.
    if (const std::string problem = io::input_problem(path_); !problem.empty())
      throw CheckpointError(path_ + ": " + problem);
    const htri_t is = H5Fis_hdf5(path_.c_str());
    if (is <= 0) {
      H5Eclear2(H5E_DEFAULT);
      fail("not an HDF5 file (empty, truncated before its superblock, or another format)");
    }
    // Strong close: whatever a failed read left open goes with the file.
    Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    if (fapl.get() < 0 || H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0) fail("property list");
    const hid_t f = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, fapl.get());
    if (f < 0) {
      const std::string d = hdf5_detail();
      fail("HDF5 cannot open it (truncated or corrupt file" + (d.empty() ? "" : ": " + d) + ")");
    }
    file_ = Hid(f, H5Fclose);
  }
  hid_t root() const { return file_.get(); }

  bool exists(hid_t parent, const std::string& name) const {
    const htri_t e = H5Lexists(parent, name.c_str(), H5P_DEFAULT);
    H5Eclear2(H5E_DEFAULT);
    return e > 0;
  }

  Hid group(hid_t parent, const std::string& name, const std::string& full) const {
    if (!exists(parent, name)) fail("missing group " + full);
    const hid_t g = H5Gopen2(parent, name.c_str(), H5P_DEFAULT);
    if (g < 0) fail("cannot open group " + full + " (" + hdf5_detail() + ")");
    return Hid(g, H5Gclose);
  }

  Hid attribute(hid_t obj, const std::string& name, const std::string& full) const {
    const htri_t e = H5Aexists(obj, name.c_str());
    H5Eclear2(H5E_DEFAULT);
    if (e <= 0) fail("missing attribute " + full);
    const hid_t a = H5Aopen(obj, name.c_str(), H5P_DEFAULT);
    if (a < 0) fail("cannot open attribute " + full + " (" + hdf5_detail() + ")");
    return Hid(a, H5Aclose);
  }

  // Type class and size of a dataset or attribute against T.
  template <class T>
  void check_type(hid_t type, const std::string& full) const {
    const H5T_class_t cls = H5Tget_class(type);
    const std::size_t size = H5Tget_size(type);
    bool ok = cls == H5Type<T>::kClass && size == sizeof(T);
    if (ok && cls == H5T_INTEGER)
      ok = (H5Tget_sign(type) == H5T_SGN_NONE) == std::is_unsigned<T>::value;
    if (!ok)
      fail(full + " has the wrong type (expected " + (H5Type<T>::kClass == H5T_FLOAT ? "float" : "integer") +
           " of " + std::to_string(sizeof(T)) + " bytes)");
  }

  template <class T>
  T attr(hid_t obj, const std::string& name, const std::string& where) const {
    const std::string full = "attribute " + where + "/" + name;
    Hid a = attribute(obj, name, full);
    Hid type(H5Aget_type(a.get()), H5Tclose);
    if (type.get() < 0) fail(full + ": no type");
    check_type<T>(type.get(), full);
    Hid space(H5Aget_space(a.get()), H5Sclose);
    if (space.get() < 0 || H5Sget_simple_extent_npoints(space.get()) != 1) fail(full + " is not a scalar");
    T v{};
    if (H5Aread(a.get(), H5Type<T>::mem(), &v) < 0) fail("cannot read " + full + " (" + hdf5_detail() + ")");
    return v;
  }

  // A 1-D dataset of T; expected < 0 accepts any length.
  template <class T>
  std::vector<T> column(hid_t parent, const std::string& name, const std::string& where,
                        long long expected) const {
    const std::string full = "dataset " + where + "/" + name;
    if (!exists(parent, name)) fail("missing " + full);
    Hid ds(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (ds.get() < 0) fail("cannot open " + full + " (" + hdf5_detail() + ")");
    Hid type(H5Dget_type(ds.get()), H5Tclose);
    if (type.get() < 0) fail(full + ": no type");
    check_type<T>(type.get(), full);
    Hid space(H5Dget_space(ds.get()), H5Sclose);
    if (space.get() < 0 || H5Sget_simple_extent_ndims(space.get()) != 1) fail(full + " is not one-dimensional");
    hsize_t dims[1] = {0};
    H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    if (expected >= 0 && dims[0] != static_cast<hsize_t>(expected))
      fail(full + " has " + std::to_string(dims[0]) + " elements, expected " + std::to_string(expected));
    // Refuse before allocating what the file cannot hold (a corrupt extent).
    const haddr_t storage = H5Dget_storage_size(ds.get());
    if (dims[0] > 0 && storage < dims[0] * sizeof(T))
      fail(full + " claims " + std::to_string(dims[0]) + " elements but stores " +
           std::to_string(storage) + " bytes (truncated)");
    std::vector<T> v(dims[0]);
    if (!v.empty() && H5Dread(ds.get(), H5Type<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      fail("cannot read " + full + " (truncated or corrupt: " + hdf5_detail() + ")");
    const auto sum = attr<std::uint64_t>(ds.get(), "fnv1a64", where + "/" + name);
    if (sum != fnv1a64(v.data(), v.size() * sizeof(T)))
      fail(full + ": checksum mismatch (the data is corrupt)");
    return v;
  }

  std::vector<std::string> strings(hid_t parent, const std::string& name, const std::string& where) const {
    const auto bytes = column<std::uint8_t>(parent, name, where, -1);
    if (!bytes.empty() && bytes.back() != 0) fail("dataset " + where + "/" + name + " is not NUL-terminated text");
    std::vector<std::string> out;
    std::size_t from = 0;
    for (std::size_t i = 0; i < bytes.size(); ++i)
      if (bytes[i] == 0) {
        out.emplace_back(bytes.begin() + static_cast<std::ptrdiff_t>(from), bytes.begin() + static_cast<std::ptrdiff_t>(i));
        from = i + 1;
      }
    return out;
  }

  std::string text(hid_t parent, const std::string& name, const std::string& where) const {
    const auto v = strings(parent, name, where);
    if (v.size() != 1) fail("dataset " + where + "/" + name + " does not hold exactly one text");
    return v[0];
  }

  StateRecord record(hid_t parent, const std::string& name, const std::string& where) const {
    const std::string full = where + "/" + name;
    Hid g = group(parent, name, full);
    StateRecord r;
    for (const char* kind : {"reals", "ints"}) {
      const std::string part = full + "/" + kind;
      Hid k = group(g.get(), kind, part);
      const auto names = strings(k.get(), "names", part);
      const auto offsets = column<std::int64_t>(k.get(), "offsets", part,
                                                static_cast<long long>(names.size() + 1));
      const auto fill = [&](const auto& values, auto& out) {
        if (offsets.front() != 0 || static_cast<std::size_t>(offsets.back()) != values.size())
          fail("dataset " + part + "/offsets does not span " + part + "/values");
        for (std::size_t i = 0; i + 1 < offsets.size(); ++i)
          if (offsets[i + 1] < offsets[i]) fail("dataset " + part + "/offsets is not ascending");
        for (std::size_t i = 0; i < names.size(); ++i)
          out[names[i]].assign(values.begin() + offsets[i], values.begin() + offsets[i + 1]);
      };
      if (kind[0] == 'r')
        fill(column<double>(k.get(), "values", part, -1), r.reals);
      else
        fill(column<std::int64_t>(k.get(), "values", part, -1), r.ints);
    }
    return r;
  }

 private:
  std::string path_;
  Hid file_;
};

std::int64_t bits_of(double v) {
  std::int64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}
double double_of(std::int64_t b) {
  double v;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

// Particle columns in storage order, with their dataset names.
template <class P, class F>
void for_each_column(P& p, F&& f) {
  f("x", p.x);
  f("z", p.z);
  f("vx", p.vx);
  f("vz", p.vz);
  f("omega", p.omega);
  f("fx", p.fx);
  f("fz", p.fz);
  f("torque", p.torque);
  f("radius", p.radius);
  f("mass", p.mass);
  f("inv_mass", p.inv_mass);
  f("inv_inertia", p.inv_inertia);
  f("x0", p.x0);
  f("z0", p.z0);
  f("wall_xi_0", p.wall_xi[0]);
  f("wall_xi_1", p.wall_xi[1]);
  f("wall_xi_2", p.wall_xi[2]);
  f("wall_xi_3", p.wall_xi[3]);
}

// /engine: scalars, particle columns, springs and the integrator's record.
void write_engine(const Writer& w, hid_t root, const EngineState& e) {
  Hid engine = w.group(root, "engine");
  const hid_t eg = engine.get();
  // Scalars in one checksummed dataset (an attribute has no checksum of its own).
  w.column(eg, "scalars", std::vector<std::int64_t>{
                              e.step, e.rebuilds, e.rebuilds_since_resort, e.parity,
                              static_cast<std::int64_t>(e.tick), e.threads,
                              static_cast<std::int64_t>(e.particles.size()),
                              static_cast<std::int64_t>(e.pair_count),
                              static_cast<std::int64_t>(e.pair_checksum), bits_of(e.dt)});
  {
    Hid particles = w.group(eg, "particles");
    for_each_column(e.particles, [&](const char* name, const Particles::Reals& v) {
      w.column(particles.get(), name, std::vector<double>(v.begin(), v.end()));
    });
    w.column(particles.get(), "id", e.particles.id);
    w.column(particles.get(), "flags", e.particles.flags);
  }
  w.column(eg, "xi_0", e.xi[0]);
  w.column(eg, "xi_1", e.xi[1]);
  w.column(eg, "stamp_0", e.stamp[0]);
  w.column(eg, "stamp_1", e.stamp[1]);
  w.record(eg, "integrator", e.integrator);
}

// /run: the driver's counters and the rows of every observable series.
void write_run(const Writer& w, hid_t root, const RunCounters& r) {
  Hid run = w.group(root, "run");
  w.column(run.get(), "counters", std::vector<std::int64_t>{
                                      r.total_steps, r.frames_written, r.next_frame_step,
                                      r.last_frame_step, r.segments, bits_of(r.wall_seconds)});
  w.strings(run.get(), "output", {r.output});
  std::vector<std::string> names;
  std::vector<std::int64_t> rows;
  for (const auto& s : r.observable_rows) {
    names.push_back(s.name);
    rows.push_back(s.rows);
  }
  w.strings(run.get(), "series_names", names);
  w.column(run.get(), "series_rows", rows);
}

// /engine, checked: sizes against the stored counts, ids a permutation of the disks.
EngineState read_engine(const Reader& r, hid_t root) {
  EngineState e;
  Hid engine = r.group(root, "engine", "/engine");
  const hid_t eg = engine.get();
  const auto scalars = r.column<std::int64_t>(eg, "scalars", "/engine", 10);
  e.step = scalars[0];
  e.rebuilds = scalars[1];
  e.rebuilds_since_resort = static_cast<int>(scalars[2]);
  e.parity = static_cast<int>(scalars[3]);
  e.tick = static_cast<std::uint32_t>(scalars[4]);
  e.threads = static_cast<int>(scalars[5]);
  const std::int64_t disks = scalars[6];
  e.pair_count = static_cast<std::uint64_t>(scalars[7]);
  e.pair_checksum = static_cast<std::uint64_t>(scalars[8]);
  e.dt = double_of(scalars[9]);
  if (scalars[7] < 0 || scalars[7] > (1ll << 40)) r.fail("/engine/scalars: pair count " + std::to_string(scalars[7]));
  if (disks < 1 || disks > (1ll << 31)) r.fail("attribute /engine/disks = " + std::to_string(disks));
  if (e.step < 0) r.fail("attribute /engine/step = " + std::to_string(e.step));
  if (e.parity != 0 && e.parity != 1) r.fail("attribute /engine/parity = " + std::to_string(e.parity));
  {
    Hid particles = r.group(eg, "particles", "/engine/particles");
    for_each_column(e.particles, [&](const char* name, Particles::Reals& v) {
      const auto column = r.column<double>(particles.get(), name, "/engine/particles", disks);
      v.assign(column.begin(), column.end());
    });
    e.particles.id = r.column<std::int32_t>(particles.get(), "id", "/engine/particles", disks);
    e.particles.flags = r.column<std::uint8_t>(particles.get(), "flags", "/engine/particles", disks);
  }
  const auto pairs = static_cast<long long>(e.pair_count);
  e.xi[0] = r.column<double>(eg, "xi_0", "/engine", pairs);
  e.xi[1] = r.column<double>(eg, "xi_1", "/engine", pairs);
  e.stamp[0] = r.column<std::uint32_t>(eg, "stamp_0", "/engine", pairs);
  e.stamp[1] = r.column<std::uint32_t>(eg, "stamp_1", "/engine", pairs);
  e.integrator = r.record(eg, "integrator", "/engine");
  // Every id exactly once: the storage order is a permutation of the disks.
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(disks), 0);
  for (std::int32_t id : e.particles.id) {
    if (id < 0 || id >= disks || seen[static_cast<std::size_t>(id)])
      r.fail("dataset /engine/particles/id is not a permutation of 0.." + std::to_string(disks - 1));
    seen[static_cast<std::size_t>(id)] = 1;
  }
  return e;
}

// /run, checked.
RunCounters read_run(const Reader& r, hid_t root) {
  RunCounters rc;
  Hid run = r.group(root, "run", "/run");
  const auto counters = r.column<std::int64_t>(run.get(), "counters", "/run", 6);
  rc.total_steps = counters[0];
  rc.frames_written = counters[1];
  rc.next_frame_step = counters[2];
  rc.last_frame_step = counters[3];
  rc.segments = counters[4];
  rc.wall_seconds = double_of(counters[5]);
  rc.output = r.text(run.get(), "output", "/run");
  const auto names = r.strings(run.get(), "series_names", "/run");
  const auto rows = r.column<std::int64_t>(run.get(), "series_rows", "/run",
                                           static_cast<long long>(names.size()));
  for (std::size_t i = 0; i < names.size(); ++i) rc.observable_rows.push_back({names[i], rows[i]});
  if (rc.frames_written < 0) r.fail("attribute /run/frames_written is negative");
  return rc;
}

}  // namespace

void write_checkpoint(const std::string& path, const Checkpoint& c, std::int64_t version) {
  hdf5::ErrorSilencer silence;
  // Issue 13: never rename over a device, FIFO or folder; a symlink's target is replaced, the link stays.
  const std::string target = io::replace_target(path);
  const std::string tmp = io::temporary_for(target);
  {
    Writer w(tmp);
    try {
      w.create();
      const hid_t root = w.root();
      w.attr<std::int64_t>(root, "vibrodem_checkpoint_version", version);
      w.attr_string(root, "format", "vibrodem checkpoint");
      w.attr_string(root, "created_by", VIBRODEM_VERSION);

      Hid scene = w.group(root, "scene");
      w.strings(scene.get(), "text", {c.scene_text});
      w.strings(scene.get(), "source", {c.scene_source});
      w.strings(scene.get(), "overrides", c.overrides);

      write_engine(w, root, c.engine);
      w.record(root, "observers", c.observers);

      write_run(w, root, c.run);
      scene.reset();
      w.close();
    } catch (...) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw;
    }
  }
  fsync_path(tmp, false, tmp);
  std::error_code ec;
  io::replace_target(target);  // still a regular file (or absent) just before the rename
  fs::rename(tmp, target, ec);
  if (ec) throw CheckpointError(path + ": cannot rename " + tmp + " over it: " + ec.message());
  const fs::path dir = fs::absolute(fs::path(target)).parent_path();
  fsync_path(dir.string(), true, dir.string());
}

Checkpoint read_checkpoint(const std::string& path) {
  hdf5::ErrorSilencer silence;
  Reader r(path);
  r.open();
  const hid_t root = r.root();
  {
    const htri_t e = H5Aexists(root, "vibrodem_checkpoint_version");
    H5Eclear2(H5E_DEFAULT);
    if (e <= 0)
      r.fail("no /vibrodem_checkpoint_version attribute: a foreign HDF5 file (an H5MD trajectory?), "
             "not written by vibrodem's checkpoint writer");
  }
  const auto version = r.attr<std::int64_t>(root, "vibrodem_checkpoint_version", "");
  if (version != kCheckpointVersion)
    r.fail("format version " + std::to_string(version) + "; this vibrodem (" VIBRODEM_VERSION
           ") reads version " + std::to_string(kCheckpointVersion));
  Checkpoint c;
  Hid scene = r.group(root, "scene", "/scene");
  c.scene_text = r.text(scene.get(), "text", "/scene");
  c.scene_source = r.text(scene.get(), "source", "/scene");
  c.overrides = r.strings(scene.get(), "overrides", "/scene");

  c.engine = read_engine(r, root);
  c.observers = r.record(root, "observers", "");

  c.run = read_run(r, root);
  return c;
}

}  // namespace vibrodem
