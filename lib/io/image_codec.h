// lib/io's access to its general image codec module (io/image_codec_module.h), loaded on first
// use and kept for the life of the process. Internal to lib/io.
// Where the module is looked for, first found wins:
//  1. $HDC_IO_CODEC_MODULE, when set (only there);
//  2. beside the binary holding lib/io (the program, or the Python extension), as installed;
//  3. where this build tree put it.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "io/image_codec_module.h"

namespace hdc::io {

// The opened file with its properties; throws IoError naming `path` (prefixed by `what`, e.g.
// "cannot decode image") when the module cannot be loaded or the file not opened.
std::unique_ptr<codec::Reader> open_with_codec(const std::filesystem::path& path,
                                               bool unassociated_alpha, const char* what);

// Writes `file` through the module (format by its extension); throws IoError naming `named`
// (the target of an atomic write whose temporary file `file` is).
void write_with_codec(const std::filesystem::path& file, const std::filesystem::path& named,
                      const codec::WriteSpec& spec, const void* pixels);

}  // namespace hdc::io
