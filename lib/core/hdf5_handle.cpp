#include "core/hdf5_handle.h"

#include <utility>

namespace hdc::core {
namespace {

std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}

herr_t keep_innermost(unsigned n, const H5E_error2_t* error, void* data) {
  // The walk goes from the innermost call outwards: keep the first description.
  auto* out = static_cast<std::string*>(data);
  if (n == 0 && error->desc != nullptr) *out = error->desc;
  return 0;
}

}  // namespace

Hdf5Lock::Hdf5Lock() : guard_(hdf5_mutex()) {
  static const bool initialised = [] {
    H5dont_atexit();  // must precede the library's initialisation (any other call)
    return true;
  }();
  (void)initialised;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

Hdf5Handle::Hdf5Handle(Hdf5Handle&& other) noexcept
    : id_(std::exchange(other.id_, -1)), close_(other.close_) {}

Hdf5Handle& Hdf5Handle::operator=(Hdf5Handle&& other) noexcept {
  if (this != &other) {
    close();
    id_ = std::exchange(other.id_, -1);
    close_ = other.close_;
  }
  return *this;
}

bool Hdf5Handle::close() {
  if (id_ < 0 || close_ == nullptr) return true;
  const herr_t status = close_(id_);
  id_ = -1;
  return status >= 0;
}

std::string hdf5_error_detail() {
  std::string innermost;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &innermost);
  // The file drivers' messages carry the OS error as "error message = '...'"; that part is
  // what a user can act on.
  const std::string key = "error message = '";
  const auto at = innermost.find(key);
  if (at != std::string::npos) {
    const auto begin = at + key.size();
    const auto end = innermost.find('\'', begin);
    return innermost.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
  }
  return innermost;
}

}  // namespace hdc::core
