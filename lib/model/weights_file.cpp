#include "model/weights_file.h"

#include <hdf5.h>

#include <cmath>
#include <vector>

#include "core/hdf5_handle.h"
#include "model/error.h"

namespace hdc::model {
namespace {

using Handle = core::Hdf5Handle;

std::string prefix(const std::filesystem::path& path) {
  return "weights file '" + path.string() + "': ";
}

std::string read_string_attribute(hid_t obj, const char* name, const std::filesystem::path& path) {
  if (H5Aexists(obj, name) <= 0)
    throw ModelError(prefix(path) + "root attribute '" + name + "' is missing");
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  if (!attr.ok() || !type.ok() || H5Tget_class(type.get()) != H5T_STRING)
    throw ModelError(prefix(path) + "root attribute '" + name + "' is not a string");
  std::string value;
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    char* buffer = nullptr;
    if (H5Aread(attr.get(), mem.get(), &buffer) < 0 || buffer == nullptr)
      throw ModelError(prefix(path) + "cannot read root attribute '" + name + "'");
    value = buffer;
    H5free_memory(buffer);
  } else {
    std::size_t size = H5Tget_size(type.get());
    std::vector<char> buffer(size + 1, '\0');
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), size + 1);
    if (H5Aread(attr.get(), mem.get(), buffer.data()) < 0)
      throw ModelError(prefix(path) + "cannot read root attribute '" + name + "'");
    value = buffer.data();
  }
  return value;
}

long long read_int_attribute(hid_t obj, const char* name, const std::filesystem::path& path) {
  if (H5Aexists(obj, name) <= 0)
    throw ModelError(prefix(path) + "root attribute '" + name + "' is missing");
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  if (!attr.ok() || !type.ok() || H5Tget_class(type.get()) != H5T_INTEGER)
    throw ModelError(prefix(path) + "root attribute '" + name + "' is not an integer");
  long long value = 0;
  if (H5Aread(attr.get(), H5T_NATIVE_LLONG, &value) < 0)
    throw ModelError(prefix(path) + "cannot read root attribute '" + name + "'");
  return value;
}

Tensor read_dataset(hid_t group, const std::string& name, const std::string& where,
                    const std::filesystem::path& path) {
  Handle set(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!set.ok()) throw ModelError(prefix(path) + "cannot open dataset '" + where + "'");
  Handle type(H5Dget_type(set.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_FLOAT)
    throw ModelError(prefix(path) + "dataset '" + where + "' is not floating point (float32 " +
                     "expected)");
  Handle space(H5Dget_space(set.get()), H5Sclose);
  int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) throw ModelError(prefix(path) + "cannot read the shape of dataset '" + where + "'");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  std::vector<std::int64_t> shape(dims.begin(), dims.end());
  Tensor t(shape);
  if (t.size() > 0 &&
      H5Dread(set.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data()) < 0)
    throw ModelError(prefix(path) + "cannot read dataset '" + where +
                     "' (truncated or corrupt file?)");
  return t;
}

struct IterateState {
  std::vector<std::string> names;
};

herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<IterateState*>(data)->names.emplace_back(name);
  return 0;
}

// Buffers the runner recomputes from the config (and BN's step counter); never read, whatever
// their dtype.
bool is_recomputed_buffer(const std::string& name) {
  for (const char* suffix : {"relative_position_index", "attn_mask", "num_batches_tracked"}) {
    const std::string s(suffix);
    if (name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0)
      return true;
  }
  return false;
}

std::map<std::string, Tensor> read_group_locked(hid_t file, const std::string& group,
                                                const std::filesystem::path& path,
                                                bool skip_buffers) {
  if (H5Lexists(file, group.c_str(), H5P_DEFAULT) <= 0)
    throw ModelError(prefix(path) + "group '" + group + "' is missing");
  Handle g(H5Gopen2(file, group.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.ok()) throw ModelError(prefix(path) + "cannot open group '" + group + "'");
  IterateState state;
  if (H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_NATIVE, nullptr, collect_name, &state) < 0)
    throw ModelError(prefix(path) + "cannot list group '" + group + "' (corrupt file?)");
  std::map<std::string, Tensor> out;
  for (const std::string& name : state.names)
    if (!(skip_buffers && is_recomputed_buffer(name)))
      out.emplace(name, read_dataset(g.get(), name, group + "/" + name, path));
  return out;
}

hid_t open_file(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw ModelError(prefix(path) + "file does not exist");
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw ModelError(prefix(path) + "not a readable HDF5 file (truncated or corrupt?)");
  return file;
}

}  // namespace

namespace {

// The root attributes (format, version, arch, config) into `out`; the caller holds the lock.
void read_header_locked(hid_t file, const std::filesystem::path& path, WeightsHeader& out) {
  out.path = path;
  std::string format = read_string_attribute(file, "hdc_format", path);
  if (format != "hdc-eval-weights")
    throw ModelError(prefix(path) + "attribute 'hdc_format' is '" + format +
                     "', expected 'hdc-eval-weights'");
  long long version = read_int_attribute(file, "hdc_format_version", path);
  if (version != 1)
    throw ModelError(prefix(path) + "attribute 'hdc_format_version' is " + std::to_string(version) +
                     ", this program reads version 1");
  out.arch = read_string_attribute(file, "arch", path);
  std::string config_text = read_string_attribute(file, "config_json", path);
  try {
    out.config = nlohmann::json::parse(config_text);
  } catch (const nlohmann::json::exception& e) {
    throw ModelError(prefix(path) + "attribute 'config_json' is not valid JSON (" + e.what() + ")");
  }
  if (!out.config.is_object())
    throw ModelError(prefix(path) + "attribute 'config_json' is not a JSON object");
}

}  // namespace

WeightsHeader read_weights_header(const std::filesystem::path& path) {
  core::Hdf5Lock lock;
  Handle file(open_file(path), H5Fclose);
  WeightsHeader out;
  read_header_locked(file.get(), path, out);
  return out;
}

WeightsFile read_weights_file(const std::filesystem::path& path) {
  core::Hdf5Lock lock;
  Handle file(open_file(path), H5Fclose);
  WeightsFile out;
  read_header_locked(file.get(), path, out);
  out.tensors = read_group_locked(file.get(), "/tensors", path, true);
  for (const auto& [name, tensor] : out.tensors) {
    std::size_t bad = 0;
    const float* p = tensor.data();
    for (std::int64_t i = 0; i < tensor.size(); ++i) bad += std::isfinite(p[i]) ? 0 : 1;
    if (bad > 0) out.non_finite.emplace(name, bad);
  }
  return out;
}

std::map<std::string, Tensor> read_tensor_group(const std::filesystem::path& path,
                                                const std::string& group) {
  core::Hdf5Lock lock;
  Handle file(open_file(path), H5Fclose);
  return read_group_locked(file.get(), group, path, false);
}

}  // namespace hdc::model
