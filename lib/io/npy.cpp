#include "io/npy.h"

#include <bit>
#include <cctype>
#include <cstring>
#include <limits>
#include <string_view>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/path_checks.h"

namespace hdc::io {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the .npy code assumes a little-endian host");

constexpr std::string_view kMagic = "\x93NUMPY";

// A tiny parser for the header's Python dict literal, e.g.
// {'descr': '<f8', 'fortran_order': False, 'shape': (3, 3), }
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  void parse(std::string& descr, bool& fortran, std::vector<std::int64_t>& shape) {
    bool have_descr = false, have_order = false, have_shape = false;
    expect('{');
    while (true) {
      skip_space();
      if (peek() == '}') {
        ++pos_;
        break;
      }
      const std::string key = parse_string();
      expect(':');
      if (key == "descr") {
        descr = parse_string();
        have_descr = true;
      } else if (key == "fortran_order") {
        fortran = parse_bool();
        have_order = true;
      } else if (key == "shape") {
        shape = parse_shape();
        have_shape = true;
      } else {
        fail("unexpected header key '" + key + "'");
      }
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      expect('}');
      break;
    }
    if (!have_descr || !have_order || !have_shape)
      fail("header lacks one of 'descr', 'fortran_order', 'shape'");
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    // The message may quote header bytes: control characters would break its one line.
    std::string text = what;
    for (char& c : text)
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
    throw IoError(file_, "malformed .npy header: " + text);
  }
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void expect(char c) {
    skip_space();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string parse_string() {
    skip_space();
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a quoted string");
    ++pos_;
    const std::size_t end = text_.find(quote, pos_);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string value(text_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return value;
  }
  bool parse_bool() {
    skip_space();
    if (text_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (text_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    fail("fortran_order is not True/False");
  }
  std::vector<std::int64_t> parse_shape() {
    std::vector<std::int64_t> shape;
    expect('(');
    while (true) {
      skip_space();
      if (peek() == ')') {
        ++pos_;
        return shape;
      }
      if (!std::isdigit(static_cast<unsigned char>(peek()))) fail("shape entry is not a number");
      std::int64_t value = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        if (value > (std::numeric_limits<std::int64_t>::max() - 9) / 10) fail("shape too large");
        value = value * 10 + (text_[pos_++] - '0');
      }
      shape.push_back(value);
      skip_space();
      if (peek() == ',') {
        ++pos_;
      } else if (peek() != ')') {
        fail("expected ',' or ')' in shape");
      }
    }
  }

  std::string_view text_;
  const std::string& file_;
  std::size_t pos_ = 0;
};

std::string make_header(const std::string& descr, const std::vector<std::int64_t>& shape) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    dict += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) dict += ",";
    if (i + 1 < shape.size()) dict += " ";
  }
  dict += "), }";
  // magic(6) + version(2) + length(2) + dict + padding + '\n' is a multiple of 64.
  const std::size_t unpadded = kMagic.size() + 2 + 2 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string header(kMagic);
  header += '\x01';
  header += '\x00';
  header += static_cast<char>(dict.size() & 0xff);
  header += static_cast<char>((dict.size() >> 8) & 0xff);
  return header + dict;
}

std::int64_t checked_elements(const std::vector<std::int64_t>& shape, const std::string& file) {
  std::int64_t n = 1;
  for (const std::int64_t d : shape) {
    if (d < 0) throw IoError(file, "negative dimension in shape");
    if (d != 0 && n > std::numeric_limits<std::int64_t>::max() / 8 / d)
      throw IoError(file, "shape too large");
    n *= d;
  }
  return n;
}

template <typename T>
void write_typed(const std::filesystem::path& path, const std::vector<std::int64_t>& shape,
                 const T* data, const std::string& descr) {
  const std::int64_t n = checked_elements(shape, path.string());
  if (n > 0 && data == nullptr) throw IoError(path.string(), "no data given for a non-empty array");
  std::string bytes = make_header(descr, shape);
  const std::size_t offset = bytes.size();
  bytes.resize(offset + static_cast<std::size_t>(n) * sizeof(T));
  if (n > 0) std::memcpy(bytes.data() + offset, data, static_cast<std::size_t>(n) * sizeof(T));
  write_file_atomically(path, bytes);
}

}  // namespace

std::int64_t NpyArray::elements() const {
  std::int64_t n = 1;
  for (const std::int64_t d : shape) n *= d;
  return n;
}

namespace {

// Validates magic, header and size; returns the offset of the data and the item size.
struct Layout {
  std::string dtype;
  std::vector<std::int64_t> shape;
  std::size_t data_start = 0;
  std::size_t item = 0;
  std::size_t count = 0;
};

Layout parse_layout(const std::string& bytes, const std::string& name) {
  if (bytes.size() < kMagic.size() + 2 || std::string_view(bytes).substr(0, 6) != kMagic)
    throw IoError(name, "not a .npy file (bad magic)");
  const auto major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_len = 0;
  std::size_t header_start = 0;
  if (major == 1) {
    if (bytes.size() < 10) throw IoError(name, "truncated .npy header");
    header_len = static_cast<unsigned char>(bytes[8]) |
                 (static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw IoError(name, "truncated .npy header");
    for (int i = 0; i < 4; ++i)
      header_len |= static_cast<std::size_t>(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    header_start = 12;
  } else {
    throw IoError(name, "unsupported .npy format version " + std::to_string(major));
  }
  if (header_len > bytes.size() - header_start) throw IoError(name, "truncated .npy header");

  Layout array;
  bool fortran = false;
  HeaderParser(std::string_view(bytes).substr(header_start, header_len), name)
      .parse(array.dtype, fortran, array.shape);
  std::size_t item = 0;
  if (array.dtype == "<f4") {
    item = 4;
  } else if (array.dtype == "<f8") {
    item = 8;
  } else {
    throw IoError(name, "unsupported .npy dtype '" + array.dtype +
                            "' (only little-endian float32 '<f4' and float64 '<f8')");
  }
  if (fortran) throw IoError(name, "Fortran-order .npy arrays are not supported (need C order)");
  const std::int64_t n = checked_elements(array.shape, name);
  const std::size_t data_start = header_start + header_len;
  const std::size_t expected = static_cast<std::size_t>(n) * item;
  const std::size_t actual = bytes.size() - data_start;
  if (actual < expected)
    throw IoError(name, "truncated .npy data: " + std::to_string(actual) + " bytes, shape needs " +
                            std::to_string(expected));
  if (actual > expected)
    throw IoError(name, "trailing bytes after .npy data: " + std::to_string(actual) +
                            " bytes, shape needs " + std::to_string(expected));
  array.data_start = data_start;
  array.item = item;
  array.count = static_cast<std::size_t>(n);
  return array;
}

template <typename Out>
void convert(const std::string& bytes, const Layout& layout, std::vector<Out>& out) {
  out.resize(layout.count);
  const char* src = bytes.data() + layout.data_start;
  for (std::size_t i = 0; i < layout.count; ++i) {
    if (layout.item == 4) {
      float value;
      std::memcpy(&value, src + i * 4, 4);
      out[i] = static_cast<Out>(value);
    } else {
      double value;
      std::memcpy(&value, src + i * 8, 8);
      out[i] = static_cast<Out>(value);
    }
  }
}

}  // namespace

NpyArray parse_npy(const std::string& bytes, const std::string& name) {
  Layout layout = parse_layout(bytes, name);
  NpyArray array;
  convert(bytes, layout, array.data);
  array.shape = std::move(layout.shape);
  array.dtype = std::move(layout.dtype);
  return array;
}

std::vector<double> read_npy_f64(const std::filesystem::path& path,
                                 std::vector<std::int64_t>* shape) {
  require_regular_file(path);
  const std::string bytes = read_file(path);
  const Layout layout = parse_layout(bytes, path.string());
  std::vector<double> out;
  convert(bytes, layout, out);
  if (shape) *shape = layout.shape;
  return out;
}

NpyArray read_npy(const std::filesystem::path& path) {
  require_regular_file(path);
  return parse_npy(read_file(path), path.string());
}

void write_npy(const std::filesystem::path& path, const std::vector<std::int64_t>& shape,
               const float* data) {
  write_typed(path, shape, data, "<f4");
}

void write_npy_f64(const std::filesystem::path& path, const std::vector<std::int64_t>& shape,
                   const double* data) {
  write_typed(path, shape, data, "<f8");
}

}  // namespace hdc::io
