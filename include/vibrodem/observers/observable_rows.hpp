// ObservableRows: what the observers hand to the output, as plain data: samples of scalar
// time series, samples of vector series, and final scalars (H5mdWriter::write_observables).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vibrodem {

// One sample of a scalar series NAME (e.g. "tracers/variance"): /observables/NAME/{step,time,value}.
struct ObservableSample {
  std::string name;
  std::int64_t step = 0;
  double time = 0.0;
  double value = 0.0;
};

// One sample of a fixed-length vector series (e.g. the profile "tracers/profile").
struct ObservableVectorSample {
  std::string name;
  std::int64_t step = 0;
  double time = 0.0;
  std::vector<double> value;
};

// A final scalar of the run: /observables/summary/NAME.
struct SummaryValue {
  std::string name;
  double value = 0.0;
};

// Written in this order: samples, vector samples, summary values.
struct ObservableRows {
  std::vector<ObservableSample> samples;
  std::vector<ObservableVectorSample> vectors;
  std::vector<SummaryValue> summary;

  bool empty() const noexcept { return samples.empty() && vectors.empty() && summary.empty(); }
};

}  // namespace vibrodem
