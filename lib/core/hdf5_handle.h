// The one home for talking to the HDF5 C library: a process-wide lock and an owning handle.
// Debian's libhdf5 is not built thread-safe and keeps global state (identifier tables, the error
// stack, the free lists), so every HDF5 call of the process must run under the same lock; two
// modules with a lock each would race.
#pragma once

#include <hdf5.h>

#include <mutex>
#include <string>

namespace hdc::core {

// Holds the process-wide HDF5 lock for its lifetime (not recursive: do not nest). On first use
// it also turns off HDF5's automatic error printing (errors become our exceptions) and its
// atexit shutdown: after a failed H5Fclose (full disk) HDF5 1.10's shutdown dereferences the
// half-closed file and crashes (SIGSEGV at exit); every file we open is closed explicitly, so
// there is nothing left for the shutdown to flush.
class Hdf5Lock {
 public:
  Hdf5Lock();
  Hdf5Lock(const Hdf5Lock&) = delete;
  Hdf5Lock& operator=(const Hdf5Lock&) = delete;

 private:
  std::lock_guard<std::mutex> guard_;
};

// Owns one HDF5 identifier and closes it with the matching function (H5Fclose, H5Dclose, ...).
// The destructor ignores a failed close; where the close writes data (files, datasets being
// written) call close() and check it. Create, use and destroy under an Hdf5Lock.
class Hdf5Handle {
 public:
  Hdf5Handle() = default;
  Hdf5Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Hdf5Handle() { close(); }
  Hdf5Handle(Hdf5Handle&& other) noexcept;
  Hdf5Handle& operator=(Hdf5Handle&& other) noexcept;
  Hdf5Handle(const Hdf5Handle&) = delete;
  Hdf5Handle& operator=(const Hdf5Handle&) = delete;

  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  // Closes now; false if HDF5 reported an error (the identifier is released either way).
  bool close();

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// The most specific message on the current thread's HDF5 error stack (e.g. the operating
// system's "No space left on device" under a failed write), or empty. Call under the lock,
// right after the failing call.
std::string hdf5_error_detail();

}  // namespace hdc::core
