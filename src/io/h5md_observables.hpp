// H5mdObservables: the /observables group of an H5MD file: time series buffered in memory and
// appended in blocks, fixed-length vector series, and the scalars of /observables/summary.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "h5_series_file.hpp"

namespace vibrodem::hdf5 {

class H5mdObservables {
 public:
  // A new, empty /observables in f.
  void create(const SeriesFile& f);
  // The /observables of a file being continued: every series cut back to its rows in `rows`
  // (0 for a series not listed); a listed series with rows that the file lacks throws.
  void reopen(const SeriesFile& f, const std::vector<std::pair<std::string, std::int64_t>>& rows);

  // One sample of a scalar (length 1, !is_vector) or vector series NAME; buffered.
  void add(const SeriesFile& f, const std::string& name, std::int64_t step, double time, const double* v,
           std::size_t length, bool is_vector);
  // /observables/summary/NAME = value (rewritten if repeated).
  void write_summary_value(const SeriesFile& f, const std::string& name, double value);
  // Appends every buffered sample to its series.
  void write_pending(const SeriesFile& f);

  // Rows of every series so far, buffered samples included.
  std::vector<std::pair<std::string, std::int64_t>> rows() const;
  void close() noexcept;

 private:
  // An observable and its samples not yet in the file.
  struct Observable {
    Series series;
    std::size_t length = 0;  // elements per sample
    bool is_vector = false;
    std::vector<std::int64_t> steps;
    std::vector<double> times;
    std::vector<double> values;
  };

  Observable& observable(const SeriesFile& f, const std::string& name, std::size_t length, bool is_vector);
  static void append_pending(const SeriesFile& f, Observable& obs);

  Hid group_, summary_group_;
  std::map<std::string, Observable> observables_;
};

}  // namespace vibrodem::hdf5
