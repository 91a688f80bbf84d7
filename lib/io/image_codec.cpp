#include "io/image_codec.h"

#include <dlfcn.h>

#include <cstdlib>
#include <mutex>
#include <system_error>
#include <vector>

#include "io/error.h"

namespace hdc::io {
namespace {

constexpr const char* kModuleFile = "libhdc_io_oiio.so";

// The folder of the binary this function was linked into.
std::filesystem::path own_binary_folder() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&own_binary_folder), &info) != 0 && info.dli_fname &&
      info.dli_fname[0] == '/')
    return std::filesystem::path(info.dli_fname).parent_path();
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

std::vector<std::filesystem::path> candidates() {
  if (const char* env = std::getenv("HDC_IO_CODEC_MODULE"); env && *env) return {env};
  std::vector<std::filesystem::path> paths;
  if (const auto folder = own_binary_folder(); !folder.empty())
    paths.push_back(folder / kModuleFile);
#ifdef HDC_IO_CODEC_MODULE_BUILD_PATH
  paths.emplace_back(HDC_IO_CODEC_MODULE_BUILD_PATH);
#endif
  return paths;
}

struct Loaded {
  const codec::Module* module = nullptr;
  std::string error;  // why there is none
};

Loaded load() {
  Loaded loaded;
  std::string tried;
  for (const auto& path : candidates()) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      tried += (tried.empty() ? "" : ", ") + path.string();
      continue;
    }
    // RTLD_LOCAL: OpenImageIO's symbols stay out of the global namespace.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      loaded.error = "cannot load the image codec module " + path.string() + ": " +
                     (why ? why : "unknown error");
      return loaded;
    }
    using Entry = const codec::Module* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(handle, HDC_IO_CODEC_MODULE_SYMBOL));
    const codec::Module* module = entry ? entry() : nullptr;
    if (!module || module->abi_version != codec::kAbiVersion || !module->open || !module->write) {
      loaded.error = "the image codec module " + path.string() +
                     " is not one of this build (missing entry point or another version)";
      return loaded;
    }
    loaded.module = module;  // kept loaded for the life of the process
    return loaded;
  }
  loaded.error = "the image codec module " + std::string(kModuleFile) +
                 " (needed for formats other than PNG) was not found; looked in: " + tried +
                 " (set HDC_IO_CODEC_MODULE to its path)";
  return loaded;
}

const codec::Module& module_for(const std::filesystem::path& file, const char* what) {
  static std::once_flag once;
  static Loaded loaded;
  std::call_once(once, [] { loaded = load(); });
  if (!loaded.module) throw IoError(file.string(), std::string(what) + ": " + loaded.error);
  return *loaded.module;
}

}  // namespace

std::unique_ptr<codec::Reader> open_with_codec(const std::filesystem::path& path,
                                               bool unassociated_alpha, const char* what) {
  const codec::Module& module = module_for(path, what);
  std::string error;
  auto reader = module.open(path.string(), unassociated_alpha, error);
  if (!reader) throw IoError(path.string(), std::string(what) + ": " + error);
  return reader;
}

void write_with_codec(const std::filesystem::path& file, const std::filesystem::path& named,
                      const codec::WriteSpec& spec, const void* pixels) {
  const codec::Module& module = module_for(named, "cannot write image");
  std::string error;
  if (!module.write(file.string(), spec, pixels, error)) throw IoError(named.string(), error);
}

}  // namespace hdc::io
