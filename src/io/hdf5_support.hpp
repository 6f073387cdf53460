// HDF5 helpers shared by the trajectory writer and the checkpoint files: owned handles, the
// error-stack silencer, the innermost error message, the UTF-8 string type and C++ -> HDF5 types.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>

namespace vibrodem::hdf5 {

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
  void release() noexcept { id_ = -1; }  // forget without closing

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

// How error_detail names the innermost error: "H5Dopen2: can't open dataset" (kWithFunction,
// the trajectory writer's messages) or "can't open dataset" (kDescription, the checkpoints').
enum class Detail { kWithFunction, kDescription };

// The most specific message of the current HDF5 error stack ("" when empty); clears the stack.
inline std::string error_detail(Detail form = Detail::kWithFunction) {
  struct Walk {
    Detail form;
    std::string text;
  } walk{form, {}};
  const auto innermost = [](unsigned n, const H5E_error2_t* err, void* client) -> herr_t {
    auto& w = *static_cast<Walk*>(client);
    if (n == 0 && err != nullptr && err->desc != nullptr)
      w.text = w.form == Detail::kWithFunction ? std::string(err->func_name) + ": " + err->desc
                                               : std::string(err->desc);
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, &walk);
  H5Eclear2(H5E_DEFAULT);
  return walk.text;
}

// Variable-length UTF-8 strings (an invalid handle when HDF5 fails; callers check get()).
inline Hid string_type() {
  hid_t t = H5Tcopy(H5T_C_S1);
  if (t >= 0) {
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
  }
  return Hid(t, H5Tclose);
}

// File (little-endian, fixed) and memory (native) types of a C++ scalar, and its type class.
template <class T>
struct H5Type;
template <>
struct H5Type<double> {
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static constexpr H5T_class_t kClass = H5T_FLOAT;
};
template <>
struct H5Type<std::int64_t> {
  static hid_t file() { return H5T_STD_I64LE; }
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static constexpr H5T_class_t kClass = H5T_INTEGER;
};
template <>
struct H5Type<std::int32_t> {
  static hid_t file() { return H5T_STD_I32LE; }
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static constexpr H5T_class_t kClass = H5T_INTEGER;
};
template <>
struct H5Type<std::uint32_t> {
  static hid_t file() { return H5T_STD_U32LE; }
  static hid_t mem() { return H5T_NATIVE_UINT32; }
  static constexpr H5T_class_t kClass = H5T_INTEGER;
};
template <>
struct H5Type<std::uint8_t> {
  static hid_t file() { return H5T_STD_U8LE; }
  static hid_t mem() { return H5T_NATIVE_UINT8; }
  static constexpr H5T_class_t kClass = H5T_INTEGER;
};
template <>
struct H5Type<std::uint64_t> {
  static hid_t file() { return H5T_STD_U64LE; }
  static hid_t mem() { return H5T_NATIVE_UINT64; }
  static constexpr H5T_class_t kClass = H5T_INTEGER;
};

}  // namespace vibrodem::hdf5
