#include "io/error.h"

namespace hdc::io {
namespace {

std::string compose(const std::string& file, const std::string& what, const std::string& frame_id,
                    const std::string& field) {
  std::string message = file.empty() ? std::string("<no file>") : file;
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on literal + std::string chains.
  if (!frame_id.empty()) message.append(" [frame ").append(frame_id).append("]");
  if (!field.empty()) message.append(" [").append(field).append("]");
  message.append(": ").append(what);
  return message;
}

}  // namespace

IoError::IoError(std::string file, std::string what, std::string frame_id, std::string field)
    : hdc::Error(compose(file, what, frame_id, field)),
      file_(std::move(file)),
      frame_id_(std::move(frame_id)),
      field_(std::move(field)),
      problem_(std::move(what)) {}

}  // namespace hdc::io
