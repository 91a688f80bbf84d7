// Image files, converted to the Frame pixel conventions (io/frame.h). PNGs (most of a dataset's
// bytes) go through libpng, grey 16-bit depth and 8-bit mask PNGs first through the faster decoder
// of io/png_gray.h, which gives the same pixels and leaves anything unusual or damaged to libpng.
// EXR, JPEG and every other format go through OpenImageIO, in a module loaded on the first such
// file (io/image_codec.h).
// Every reader checks bit depth and channel count against what the caller expects and throws
// IoError naming the file; writers are atomic (temporary file + rename).
#pragma once

#include <cstddef>
#include <filesystem>
#include <opencv2/core.hpp>

namespace hdc::io {

// 8-bit colour image (PNG, JPEG, ...) with 3 or 4 channels -> CV_8UC3 in R, G, B order (alpha is
// dropped). A grey or 16-bit file is an error.
cv::Mat read_rgb(const std::filesystem::path& path);

// How the integers of a 16-bit depth file map to metres: metres = float32(value) /
// float32(units_per_metre), the correctly rounded float32 quotient. That is bit for bit what the
// official loaders compute (np.array(Image.open(f), dtype=np.float32) / N; TransCG: N = 1000 for
// the D435's millimetres, 4000 for the L515's quarter millimetres), which a multiplication by the
// reciprocal is not (it is off by one ulp for some values). Explicit, so that a metres-per-unit
// factor cannot be passed where a divisor is meant.
struct DepthUnits {
  constexpr explicit DepthUnits(double per_metre) : units_per_metre(per_metre) {}
  double units_per_metre;
};
inline constexpr DepthUnits kMillimetres{1000.0};

// Depth image -> CV_32FC1 metres, 0 = no depth.
//  - 16-bit single-channel PNG (or other uint16 file): value / units (see DepthUnits). An 8-bit
//    file is an error ("8-bit image where 16-bit depth is expected").
//  - Floating-point file (EXR half or float): channel R, else Y, else the first, stored in metres
//    (as stored, float32); `units` does not apply (float files store metres).
// Non-finite values (NaN, +-Inf) and negative values are "no depth" and become 0; the number of
// non-finite pixels is stored in *non_finite when given (so callers can report it).
cv::Mat read_depth(const std::filesystem::path& path, DepthUnits units,
                   std::size_t* non_finite = nullptr);

// 8-bit mask (first channel if several) -> CV_8UC1, nonzero -> 255. 16-bit/float is an error.
cv::Mat read_mask(const std::filesystem::path& path);

// Channel R of a floating-point file (EXR half or float) -> CV_32FC1 as stored, NaN and
// infinities kept: what OpenEXR's InputFile::channel("R", FLOAT) gives (the DREDS loader reads
// its mask.exr so). A file without a channel named R, or with integer samples, is an error.
cv::Mat read_float_channel_r(const std::filesystem::path& path);

// Label image (e.g. instance ids): a 1-channel 8- or 16-bit PNG -> CV_32SC1 with the stored
// integers, what numpy gives for a grey PNG opened with PIL. Colour, grey+alpha and palette files
// are errors (a palette's indices are not kept by the decoder).
cv::Mat read_label_png(const std::filesystem::path& path);

// Resolution of an image file without decoding pixels. Throws IoError.
cv::Size read_image_size(const std::filesystem::path& path);

// CV_32FC1 metres -> single-channel uint16 PNG holding round(metres * units_per_metre);
// non-finite or non-positive -> 0. Values beyond the uint16 range are an error.
void write_depth_png16(const std::filesystem::path& path, const cv::Mat& metres,
                       double units_per_metre);

// CV_32FC1 metres -> EXR with channels R, G, B (identical, as ClearGrasp stores depth), ZIP
// compressed; `half` stores 16-bit half floats (like the released files), else 32-bit float.
void write_depth_exr(const std::filesystem::path& path, const cv::Mat& metres, bool half = false);

// CV_32FC3 (channels stored as R, G, B in that order) -> ZIP-compressed EXR, e.g. normals.
void write_exr_rgb(const std::filesystem::path& path, const cv::Mat& rgb, bool half = false);

// CV_8UC3 R,G,B -> 8-bit file, format by extension (.png, .jpg with `jpeg_quality`).
void write_rgb(const std::filesystem::path& path, const cv::Mat& rgb, int jpeg_quality = 95);

// CV_8UC1 -> 8-bit single-channel PNG.
void write_mask(const std::filesystem::path& path, const cv::Mat& mask);

}  // namespace hdc::io
