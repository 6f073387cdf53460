// H5mdWriter: H5MD 1.1 layout written with the HDF5 C API; every failure becomes a runtime_error.
#include "vibrodem/io/h5md_writer.hpp"
#include "vibrodem/io/output_path.hpp"

#include <hdf5.h>

#include <algorithm>
#include <map>
#include <stdexcept>
#include <utility>

#ifndef VIBRODEM_VERSION
#define VIBRODEM_VERSION "0.1.0"
#endif

namespace vibrodem {
namespace {

// Chunks stay below this size; a chunk holds at most this many frames (samples).
constexpr std::size_t kChunkBytes = 512 * 1024;
constexpr hsize_t kMaxChunkFramesParticles = 64;
constexpr hsize_t kMaxChunkFramesScalar = 1024;
// Buffered observable samples are written once this many are pending.
constexpr std::size_t kMaxPendingSamples = 4096;

// Owns one HDF5 identifier and closes it with the matching H5*close function.
class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Hid(Hid&& other) noexcept : id_(other.id_), closer_(other.closer_) { other.id_ = -1; }
  Hid& operator=(Hid&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = other.id_;
      closer_ = other.closer_;
      other.id_ = -1;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() { reset(); }

  void reset() noexcept {
    if (id_ >= 0 && closer_ != nullptr) closer_(id_);
    id_ = -1;
  }
  hid_t get() const noexcept { return id_; }

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

// Turns off HDF5's printing of its error stack for the scope; restores the previous handler.
class ErrorSilencer {
 public:
  ErrorSilencer() {
    if (H5Eget_auto2(H5E_DEFAULT, &func_, &data_) < 0) {
      func_ = nullptr;
      data_ = nullptr;
    }
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~ErrorSilencer() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  ErrorSilencer(const ErrorSilencer&) = delete;
  ErrorSilencer& operator=(const ErrorSilencer&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

herr_t innermost_error(unsigned n, const H5E_error2_t* err, void* client) {
  if (n == 0 && err != nullptr && err->desc != nullptr) {
    *static_cast<std::string*>(client) = std::string(err->func_name) + ": " + err->desc;
  }
  return 0;
}

// The most specific message of the current HDF5 error stack ("" when empty).
std::string hdf5_error_detail() {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

// One time-dependent H5MD element: a group holding step[F], time[F] and value[F][row_dims...].
struct Series {
  std::string name;  // full path, for messages
  Hid group, step, time, value;
  std::vector<hsize_t> row_dims;
  hid_t mem_type = -1;
  hsize_t count = 0;
};

// An observable and its samples not yet in the file.
struct Observable {
  Series series;
  std::size_t length = 0;  // elements per sample
  bool is_vector = false;
  std::vector<std::int64_t> steps;
  std::vector<double> times;
  std::vector<double> values;
};

const char* init_name(InitKind kind) {
  switch (kind) {
    case InitKind::kCrystalA: return "crystal_a";
    case InitKind::kCrystalB: return "crystal_b";
    case InitKind::kRandom: return "random";
    case InitKind::kList: return "list";
  }
  return "unknown";
}

// "a/b" is fine; "", "/a", "a/", "a//b" are not.
bool valid_path_name(const std::string& name) {
  return !name.empty() && name.front() != '/' && name.back() != '/' &&
         name.find("//") == std::string::npos && name != ".";
}

}  // namespace

struct H5mdWriter::Impl {
  std::string path;
  H5mdOptions opt;
  std::size_t n = 0;
  std::int64_t frames = 0;
  bool static_written = false;

  Hid file;
  Hid particles_group;
  Hid observables_group;
  Hid summary_group;
  Series edges, offset, position, velocity, angular_velocity, id;
  std::map<std::string, Observable> observables;

  std::vector<double> buf2;  // one frame of 2-vectors, interleaved
  std::vector<std::int32_t> ids;

  [[noreturn]] void fail(const std::string& what) const {
    std::string detail = hdf5_error_detail();
    // Issue 13: a failed system call is reported by its cause alone ("No space left on device").
    const std::string cause = io::cause_of_hdf5_error(detail);
    if (!cause.empty()) throw io::WriteError(path + ": cannot write the H5MD file: " + cause + " (" + what + ")");
    std::string msg = path + ": " + what;
    if (!detail.empty()) msg += ": " + detail;
    throw std::runtime_error(msg);
  }

  template <class T>
  T check(T status, const std::string& what) const {
    if (status < 0) fail(what);
    return status;
  }

  Hid plist(hid_t cls, const std::string& what) const {
    return Hid(check(H5Pcreate(cls), what + ": property list"), H5Pclose);
  }

  Hid make_group(hid_t parent, const std::string& name, const std::string& full) const {
    Hid lcpl = plist(H5P_LINK_CREATE, full);
    check(H5Pset_create_intermediate_group(lcpl.get(), 1), full + ": link property");
    return Hid(check(H5Gcreate2(parent, name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                     "cannot create group " + full),
               H5Gclose);
  }

  static Hid string_type() {
    hid_t t = H5Tcopy(H5T_C_S1);
    if (t >= 0) {
      H5Tset_size(t, H5T_VARIABLE);
      H5Tset_cset(t, H5T_CSET_UTF8);
    }
    return Hid(t, H5Tclose);
  }

  void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                    bool scalar, const std::string& where) const {
    const std::string what = "attribute " + where + "/" + name;
    Hid type = string_type();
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

  void attr_string(hid_t obj, const std::string& name, const std::string& value,
                   const std::string& where) const {
    attr_strings(obj, name, {value}, true, where);
  }

  // Numeric attribute: scalar when count == 1 and !force_array, else a 1-D array.
  void attr_numeric(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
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

  void attr_double(hid_t obj, const std::string& name, double v, const std::string& where) const {
    attr_numeric(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, 1, false, where);
  }

  void attr_int64(hid_t obj, const std::string& name, std::int64_t v,
                  const std::string& where) const {
    attr_numeric(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, 1, false, where);
  }

  void string_dataset(hid_t parent, const std::string& name, const std::string& value,
                      const std::string& where) const {
    const std::string what = "dataset " + where + "/" + name;
    Hid type = string_type();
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

  // A fixed-size 1-D dataset of n elements.
  void fixed_dataset(hid_t parent, const std::string& name, hid_t file_type, hid_t mem_type,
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

  // An empty dataset of shape (0, row_dims...), unlimited along the first axis, chunked so
  // that a chunk is at most kChunkBytes and max_frames frames.
  Hid extensible_dataset(hid_t parent, const std::string& name, hid_t file_type,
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
    if (opt.compression_level > 0) {
      check(H5Pset_shuffle(dcpl.get()), what + ": shuffle filter");
      check(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(opt.compression_level)),
            what + ": deflate filter");
    }
    return Hid(check(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                dcpl.get(), H5P_DEFAULT),
                     "cannot create " + what),
               H5Dclose);
  }

  Series make_series(hid_t parent, const std::string& name, const std::string& full,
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

  // Appends rows [count, count + rows) to one dataset of a series.
  void append_rows(const Series& s, hid_t ds, hid_t mem_type, const std::vector<hsize_t>& row,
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

  void append(Series& s, const std::int64_t* steps, const double* times, const void* values,
              hsize_t rows) const {
    append_rows(s, s.step.get(), H5T_NATIVE_INT64, {}, steps, rows, "dataset " + s.name + "/step");
    append_rows(s, s.time.get(), H5T_NATIVE_DOUBLE, {}, times, rows, "dataset " + s.name + "/time");
    append_rows(s, s.value.get(), s.mem_type, s.row_dims, values, rows,
                "dataset " + s.name + "/value");
    s.count += rows;
  }

  void write_header(const Scene& scene) {
    const hid_t root = file.get();
    Hid h5md = make_group(root, "h5md", "/h5md");
    const int version[2] = {1, 1};
    attr_numeric(h5md.get(), "version", H5T_STD_I32LE, H5T_NATIVE_INT, version, 2, true, "/h5md");
    Hid author = make_group(h5md.get(), "author", "/h5md/author");
    attr_string(author.get(), "name", opt.author, "/h5md/author");
    Hid creator = make_group(h5md.get(), "creator", "/h5md/creator");
    attr_string(creator.get(), "name", "vibrodem", "/h5md/creator");
    attr_string(creator.get(), "version", VIBRODEM_VERSION, "/h5md/creator");

    Hid params = make_group(root, "parameters", "/parameters");
    string_dataset(params.get(), "scene", scene.text, "/parameters");
    std::string overrides;
    for (const auto& [key, value] : scene.overrides) {
      if (!overrides.empty()) overrides += '\n';
      overrides += key + "=" + value;
    }
    string_dataset(params.get(), "overrides", overrides, "/parameters");
    string_dataset(params.get(), "source", scene.source, "/parameters");

    const std::string pv = "/parameters/vibrodem";
    Hid vib = make_group(params.get(), "vibrodem", pv);
    const hid_t g = vib.get();
    attr_double(g, "gravity", scene.gravity, pv);
    attr_double(g, "box_width", scene.box.width, pv);
    attr_double(g, "box_height", scene.box.height, pv);
    attr_double(g, "drive_amplitude", scene.drive.amplitude, pv);
    attr_double(g, "drive_gamma", scene.drive.gamma, pv);
    attr_double(g, "drive_omega", scene.drive.omega, pv);
    attr_double(g, "drive_phase", scene.drive.phase, pv);
    attr_double(g, "drive_ramp_periods", scene.drive.ramp_periods, pv);
    attr_int64(g, "drive_move_side_walls", scene.drive.move_side_walls ? 1 : 0, pv);
    const std::pair<const char*, const ContactParams*> contacts[] = {{"", &scene.contact},
                                                                      {"wall_", &scene.wall}};
    for (const auto& [prefix, c] : contacts) {
      const std::string p = prefix;
      attr_double(g, p + "k_n", c->k_n, pv);
      attr_double(g, p + "k_t", c->k_t, pv);
      attr_double(g, p + "gamma_n", c->gamma_n, pv);
      attr_double(g, p + "gamma_t", c->gamma_t, pv);
      attr_double(g, p + "mu", c->mu, pv);
      attr_int64(g, p + "clamp_normal", c->clamp_normal ? 1 : 0, pv);
    }
    attr_int64(g, "count", scene.particles.count, pv);
    attr_int64(g, "disks", static_cast<std::int64_t>(n), pv);
    attr_double(g, "diameter", scene.particles.diameter, pv);
    attr_double(g, "density", scene.particles.density, pv);
    attr_string(g, "init", init_name(scene.particles.init), pv);
    const std::uint64_t seed = scene.particles.seed;
    attr_numeric(g, "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, &seed, 1, false, pv);

    particles_group = make_group(root, "particles/all", "/particles/all");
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
                                   H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n},
                                   kMaxChunkFramesParticles);
    id = make_series(all, "id", "/particles/all/id", H5T_STD_I32LE, H5T_NATIVE_INT32, {n},
                     kMaxChunkFramesParticles);

    observables_group = make_group(root, "observables", "/observables");
  }

  // species, radius, mass and tracer: time-independent, taken from the first frame.
  void write_static(const Snapshot& s) {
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

  void check_column(std::size_t size, const char* column, const Snapshot& s) const {
    if (size != n) {
      throw std::runtime_error(path + ": snapshot at step " + std::to_string(s.step) + " has " +
                               std::to_string(size) + " entries in column " + column +
                               ", the file holds " + std::to_string(n) + " disks");
    }
  }

  void write_frame(const Snapshot& s) {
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
  }

  void write_pending() {
    for (auto& [name, obs] : observables) {
      const hsize_t rows = obs.steps.size();
      if (rows == 0) continue;
      append(obs.series, obs.steps.data(), obs.times.data(), obs.values.data(), rows);
      obs.steps.clear();
      obs.times.clear();
      obs.values.clear();
    }
  }

  void flush() {
    write_pending();
    check(H5Fflush(file.get(), H5F_SCOPE_LOCAL), "cannot flush the file");
  }

  Observable& observable(const std::string& name, std::size_t length, bool is_vector) {
    auto it = observables.find(name);
    if (it == observables.end()) {
      if (!valid_path_name(name) || name == "summary" || name.rfind("summary/", 0) == 0) {
        throw std::runtime_error(path + ": bad observable name '" + name +
                                 "' (empty, leading/trailing '/', or 'summary')");
      }
      if (length == 0) {
        throw std::runtime_error(path + ": observable " + name + ": empty vector sample");
      }
      Observable obs;
      obs.length = length;
      obs.is_vector = is_vector;
      std::vector<hsize_t> row;
      if (is_vector) row.push_back(length);
      obs.series = make_series(observables_group.get(), name, "/observables/" + name,
                               H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, row,
                               is_vector ? kMaxChunkFramesParticles : kMaxChunkFramesScalar);
      it = observables.emplace(name, std::move(obs)).first;
    }
    Observable& obs = it->second;
    if (obs.is_vector != is_vector || obs.length != length) {
      throw std::runtime_error(
          path + ": observable " + name + ": sample of " +
          (is_vector ? "length " + std::to_string(length) : std::string("a scalar")) +
          " does not match the series (" +
          (obs.is_vector ? "length " + std::to_string(obs.length) : std::string("scalar")) + ")");
    }
    return obs;
  }

  void add_sample(Observable& obs, std::int64_t step, double time, const double* v) {
    obs.steps.push_back(step);
    obs.times.push_back(time);
    obs.values.insert(obs.values.end(), v, v + obs.length);
    if (obs.steps.size() >= kMaxPendingSamples) {
      append(obs.series, obs.steps.data(), obs.times.data(), obs.values.data(), obs.steps.size());
      obs.steps.clear();
      obs.times.clear();
      obs.values.clear();
    }
  }

  void write_summary_value(const std::string& name, double value) {
    if (name.empty() || name.find('/') != std::string::npos || name == ".") {
      throw std::runtime_error(path + ": bad summary name '" + name + "'");
    }
    const std::string full = "/observables/summary/" + name;
    if (summary_group.get() < 0) {
      summary_group = make_group(observables_group.get(), "summary", "/observables/summary");
    }
    const htri_t exists = check(H5Lexists(summary_group.get(), name.c_str(), H5P_DEFAULT),
                                "cannot look up " + full);
    Hid ds;
    if (exists > 0) {
      ds = Hid(check(H5Dopen2(summary_group.get(), name.c_str(), H5P_DEFAULT),
                     "cannot open dataset " + full),
               H5Dclose);
    } else {
      Hid space(check(H5Screate(H5S_SCALAR), full + ": dataspace"), H5Sclose);
      ds = Hid(check(H5Dcreate2(summary_group.get(), name.c_str(), H5T_IEEE_F64LE, space.get(),
                                H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     "cannot create dataset " + full),
               H5Dclose);
    }
    check(H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value),
          "cannot write dataset " + full);
  }

  // ----- Reopening for append (vibrodem resume) -----

  Hid open_group(hid_t parent, const std::string& name, const std::string& full) const {
    if (check(H5Lexists(parent, name.c_str(), H5P_DEFAULT), "cannot look up " + full) <= 0)
      throw std::runtime_error(path + ": cannot continue this file: it has no " + full);
    return Hid(check(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open group " + full),
               H5Gclose);
  }

  std::string read_string(hid_t parent, const std::string& name, const std::string& full) const {
    Hid ds(check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open dataset " + full),
           H5Dclose);
    Hid type = string_type();
    char* p = nullptr;
    check(H5Dread(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), "cannot read " + full);
    std::string out = p ? p : "";
    H5free_memory(p);
    return out;
  }

  // An existing series: its datasets, row shape and number of rows.
  Series open_series(hid_t parent, const std::string& name, const std::string& full,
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

  // Cuts a series back to `rows` rows (it must have at least that many).
  void truncate(Series& s, hsize_t rows) const {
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

  static herr_t collect_series(hid_t, const char* name, const H5L_info_t*, void* out) {
    const std::string n = name;
    const std::string tail = "/value";
    if (n.size() > tail.size() && n.compare(n.size() - tail.size(), tail.size(), tail) == 0 &&
        n.rfind("summary/", 0) != 0)
      static_cast<std::vector<std::string>*>(out)->push_back(n.substr(0, n.size() - tail.size()));
    return 0;
  }

  void reopen(const Scene& scene, std::int64_t keep_frames,
              const std::vector<std::pair<std::string, std::int64_t>>& rows) {
    const hid_t root = file.get();
    Hid params = open_group(root, "parameters", "/parameters");
    std::string overrides;
    for (const auto& [key, value] : scene.overrides) {
      if (!overrides.empty()) overrides += '\n';
      overrides += key + "=" + value;
    }
    if (read_string(params.get(), "scene", "/parameters/scene") != scene.text ||
        read_string(params.get(), "overrides", "/parameters/overrides") != overrides)
      throw std::runtime_error(path + ": cannot continue this file: its /parameters/scene or "
                               "/parameters/overrides is not the checkpoint's run (give another --output)");
    particles_group = open_group(root, "particles", "/particles");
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
    for (Series* s : {&edges, &offset, &position, &velocity, &angular_velocity, &id})
      truncate(*s, static_cast<hsize_t>(keep_frames));
    frames = keep_frames;
    static_written = check(H5Lexists(all, "species", H5P_DEFAULT), "cannot look up species") > 0;

    observables_group = open_group(root, "observables", "/observables");
    std::vector<std::string> names;
    check(H5Lvisit(observables_group.get(), H5_INDEX_NAME, H5_ITER_NATIVE, collect_series, &names),
          "cannot list /observables");
    for (const std::string& name : names) {
      Observable obs;
      obs.series = open_series(observables_group.get(), name, "/observables/" + name, H5T_NATIVE_DOUBLE);
      obs.is_vector = !obs.series.row_dims.empty();
      obs.length = obs.is_vector ? obs.series.row_dims[0] : 1;
      std::int64_t keep = 0;
      for (const auto& [n2, r] : rows)
        if (n2 == name) keep = r;
      truncate(obs.series, static_cast<hsize_t>(keep));
      observables.emplace(name, std::move(obs));
    }
    for (const auto& [name, r] : rows)
      if (r > 0 && observables.find(name) == observables.end())
        throw std::runtime_error(path + ": cannot continue this file: it has no /observables/" + name);
    if (check(H5Lexists(observables_group.get(), "summary", H5P_DEFAULT), "cannot look up summary") > 0)
      summary_group = open_group(observables_group.get(), "summary", "/observables/summary");
  }

  // Closes every object, then the file (objects first, so nothing keeps the file open).
  void close() noexcept {
    observables.clear();
    for (Series* s : {&edges, &offset, &position, &velocity, &angular_velocity, &id}) {
      s->value.reset();
      s->time.reset();
      s->step.reset();
      s->group.reset();
    }
    summary_group.reset();
    observables_group.reset();
    particles_group.reset();
    file.reset();
  }
};

H5mdWriter::H5mdWriter(const std::string& path, const Scene& scene, std::size_t n,
                       const H5mdOptions& opt)
    : impl_(std::make_unique<Impl>()) {
  ErrorSilencer silence;
  Impl& w = *impl_;
  w.path = path;
  w.opt = opt;
  w.n = n;
  if (n == 0) throw std::runtime_error(path + ": an H5MD file needs at least one disk");
  if (opt.compression_level < 0 || opt.compression_level > 9) {
    throw std::runtime_error(path + ": compression level " +
                             std::to_string(opt.compression_level) + " not in 0..9");
  }
  w.buf2.resize(2 * n);
  w.ids.resize(n);
  for (std::size_t i = 0; i < n; ++i) w.ids[i] = static_cast<std::int32_t>(i);

  // Objects in the oldest format that holds them (readable by HDF5 1.8 and later); the
  // version-0 superblock has no "open for writing" flag, so a crashed run stays readable.
  Hid fapl = w.plist(H5P_FILE_ACCESS, "file access");
  w.check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_EARLIEST, H5F_LIBVER_V18),
          "file format bounds");
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (file < 0) w.fail("cannot create the H5MD file");
  w.file = Hid(file, H5Fclose);
  try {
    w.write_header(scene);
    w.check(H5Fflush(w.file.get(), H5F_SCOPE_LOCAL), "cannot flush the file");
  } catch (...) {
    w.close();
    throw;
  }
}

H5mdWriter::H5mdWriter(const std::string& path, Append, const Scene& scene, std::size_t n,
                       std::int64_t frames,
                       const std::vector<std::pair<std::string, std::int64_t>>& rows)
    : impl_(std::make_unique<Impl>()) {
  ErrorSilencer silence;
  Impl& w = *impl_;
  w.path = path;
  w.n = n;
  if (n == 0) throw std::runtime_error(path + ": an H5MD file needs at least one disk");
  w.buf2.resize(2 * n);
  w.ids.resize(n);
  for (std::size_t i = 0; i < n; ++i) w.ids[i] = static_cast<std::int32_t>(i);
  Hid fapl = w.plist(H5P_FILE_ACCESS, "file access");
  w.check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_EARLIEST, H5F_LIBVER_V18),
          "file format bounds");
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get());
  if (file < 0) w.fail("cannot open the H5MD file to continue it");
  w.file = Hid(file, H5Fclose);
  try {
    w.reopen(scene, frames, rows);
    w.check(H5Fflush(w.file.get(), H5F_SCOPE_LOCAL), "cannot flush the file");
  } catch (...) {
    w.close();
    throw;
  }
}

std::vector<std::pair<std::string, std::int64_t>> H5mdWriter::observable_rows() const {
  std::vector<std::pair<std::string, std::int64_t>> out;
  for (const auto& [name, obs] : impl_->observables)
    out.emplace_back(name, static_cast<std::int64_t>(obs.series.count + obs.steps.size()));
  return out;
}

H5mdWriter::~H5mdWriter() {
  ErrorSilencer silence;
  try {
    impl_->write_pending();
  } catch (...) {
    // A destructor must not throw; what could not be written is lost.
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
  impl_->add_sample(impl_->observable(name, 1, false), step, time, &value);
}

void H5mdWriter::write_observable_vector(const std::string& name, std::int64_t step, double time,
                                         const std::vector<double>& value) {
  ErrorSilencer silence;
  impl_->add_sample(impl_->observable(name, value.size(), true), step, time, value.data());
}

void H5mdWriter::write_summary_value(const std::string& name, double value) {
  ErrorSilencer silence;
  impl_->write_summary_value(name, value);
}

void H5mdWriter::flush() {
  ErrorSilencer silence;
  impl_->flush();
}

std::int64_t H5mdWriter::frames_written() const { return impl_->frames; }

const std::string& H5mdWriter::path() const { return impl_->path; }

}  // namespace vibrodem
