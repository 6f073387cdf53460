// H5mdObservables: buffered observable series and summary scalars (src/io/h5md_observables.hpp).
#include "h5md_observables.hpp"

#include <stdexcept>
#include <utility>

namespace vibrodem::hdf5 {
namespace {

// Buffered observable samples are written once this many are pending.
constexpr std::size_t kMaxPendingSamples = 4096;

// "a/b" is fine; "", "/a", "a/", "a//b" are not.
bool valid_path_name(const std::string& name) {
  return !name.empty() && name.front() != '/' && name.back() != '/' &&
         name.find("//") == std::string::npos && name != ".";
}

herr_t collect_series(hid_t, const char* name, const H5L_info_t*, void* out) {
  const std::string n = name;
  const std::string tail = "/value";
  if (n.size() > tail.size() && n.compare(n.size() - tail.size(), tail.size(), tail) == 0 &&
      n.rfind("summary/", 0) != 0)
    static_cast<std::vector<std::string>*>(out)->push_back(n.substr(0, n.size() - tail.size()));
  return 0;
}

}  // namespace

void H5mdObservables::create(const SeriesFile& f) {
  group_ = f.make_group(f.file.get(), "observables", "/observables");
}

void H5mdObservables::reopen(const SeriesFile& f,
                             const std::vector<std::pair<std::string, std::int64_t>>& rows) {
  group_ = f.open_group(f.file.get(), "observables", "/observables");
  std::vector<std::string> names;
  f.check(H5Lvisit(group_.get(), H5_INDEX_NAME, H5_ITER_NATIVE, collect_series, &names),
          "cannot list /observables");
  for (const std::string& name : names) {
    Observable obs;
    obs.series = f.open_series(group_.get(), name, "/observables/" + name, H5T_NATIVE_DOUBLE);
    obs.is_vector = !obs.series.row_dims.empty();
    obs.length = obs.is_vector ? obs.series.row_dims[0] : 1;
    std::int64_t keep = 0;
    for (const auto& [n2, r] : rows)
      if (n2 == name) keep = r;
    f.truncate(obs.series, static_cast<hsize_t>(keep));
    observables_.emplace(name, std::move(obs));
  }
  for (const auto& [name, r] : rows)
    if (r > 0 && observables_.find(name) == observables_.end())
      throw std::runtime_error(f.path + ": cannot continue this file: it has no /observables/" + name);
  if (f.check(H5Lexists(group_.get(), "summary", H5P_DEFAULT), "cannot look up summary") > 0)
    summary_group_ = f.open_group(group_.get(), "summary", "/observables/summary");
}

H5mdObservables::Observable& H5mdObservables::observable(const SeriesFile& f, const std::string& name,
                                                         std::size_t length, bool is_vector) {
  auto it = observables_.find(name);
  if (it == observables_.end()) {
    if (!valid_path_name(name) || name == "summary" || name.rfind("summary/", 0) == 0) {
      throw std::runtime_error(f.path + ": bad observable name '" + name +
                               "' (empty, leading/trailing '/', or 'summary')");
    }
    if (length == 0) {
      throw std::runtime_error(f.path + ": observable " + name + ": empty vector sample");
    }
    Observable obs;
    obs.length = length;
    obs.is_vector = is_vector;
    std::vector<hsize_t> row;
    if (is_vector) row.push_back(length);
    obs.series = f.make_series(group_.get(), name, "/observables/" + name, H5T_IEEE_F64LE,
                               H5T_NATIVE_DOUBLE, row,
                               is_vector ? kMaxChunkFramesParticles : kMaxChunkFramesScalar);
    it = observables_.emplace(name, std::move(obs)).first;
  }
  Observable& obs = it->second;
  if (obs.is_vector != is_vector || obs.length != length) {
    throw std::runtime_error(
        f.path + ": observable " + name + ": sample of " +
        (is_vector ? "length " + std::to_string(length) : std::string("a scalar")) +
        " does not match the series (" +
        (obs.is_vector ? "length " + std::to_string(obs.length) : std::string("scalar")) + ")");
  }
  return obs;
}

void H5mdObservables::append_pending(const SeriesFile& f, Observable& obs) {
  const hsize_t rows = obs.steps.size();
  if (rows == 0) return;
  f.append(obs.series, obs.steps.data(), obs.times.data(), obs.values.data(), rows);
  obs.steps.clear();
  obs.times.clear();
  obs.values.clear();
}

void H5mdObservables::add(const SeriesFile& f, const std::string& name, std::int64_t step, double time,
                          const double* v, std::size_t length, bool is_vector) {
  Observable& obs = observable(f, name, length, is_vector);
  obs.steps.push_back(step);
  obs.times.push_back(time);
  obs.values.insert(obs.values.end(), v, v + obs.length);
  if (obs.steps.size() >= kMaxPendingSamples) append_pending(f, obs);
}

void H5mdObservables::write_pending(const SeriesFile& f) {
  for (auto& [name, obs] : observables_) append_pending(f, obs);
}

void H5mdObservables::write_summary_value(const SeriesFile& f, const std::string& name, double value) {
  if (name.empty() || name.find('/') != std::string::npos || name == ".") {
    throw std::runtime_error(f.path + ": bad summary name '" + name + "'");
  }
  const std::string full = "/observables/summary/" + name;
  if (summary_group_.get() < 0) {
    summary_group_ = f.make_group(group_.get(), "summary", "/observables/summary");
  }
  const htri_t exists = f.check(H5Lexists(summary_group_.get(), name.c_str(), H5P_DEFAULT),
                                "cannot look up " + full);
  Hid ds;
  if (exists > 0) {
    ds = Hid(f.check(H5Dopen2(summary_group_.get(), name.c_str(), H5P_DEFAULT),
                     "cannot open dataset " + full),
             H5Dclose);
  } else {
    Hid space(f.check(H5Screate(H5S_SCALAR), full + ": dataspace"), H5Sclose);
    ds = Hid(f.check(H5Dcreate2(summary_group_.get(), name.c_str(), H5T_IEEE_F64LE, space.get(),
                                H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     "cannot create dataset " + full),
             H5Dclose);
  }
  f.check(H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value),
          "cannot write dataset " + full);
}

std::vector<std::pair<std::string, std::int64_t>> H5mdObservables::rows() const {
  std::vector<std::pair<std::string, std::int64_t>> out;
  for (const auto& [name, obs] : observables_)
    out.emplace_back(name, static_cast<std::int64_t>(obs.series.count + obs.steps.size()));
  return out;
}

void H5mdObservables::close() noexcept {
  observables_.clear();
  summary_group_.reset();
  group_.reset();
}

}  // namespace vibrodem::hdf5
