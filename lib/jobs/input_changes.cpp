#include "jobs/input_changes.h"

#include <set>
#include <string>
#include <system_error>

namespace hdc::jobs {
namespace fs = std::filesystem;
namespace {

bool modified_since(const fs::path& file, fs::file_time_type time) {
  std::error_code ec;
  const auto modified = fs::last_write_time(file, ec);
  return ec || modified >= time;
}

}  // namespace

bool inputs_modified_since(const io::Dataset& dataset,
                           const std::vector<const io::PredictionSource*>& stores,
                           fs::file_time_type time) {
  std::set<fs::path> store_files;  // an .h5 store is one file for every frame: checked once
  for (std::size_t i = 0; i < dataset.size(); ++i) {
    const io::FrameRecord& record = dataset.record(i);
    const io::FrameSources& s = record.sources;
    for (const std::string* f : {&s.rgb, &s.raw_depth, &s.gt_depth, &s.mask, &s.intrinsics})
      if (!f->empty() && modified_since(*f, time)) return true;
    for (const io::PredictionSource* store : stores)
      for (const fs::path& f : store->files(record.id))
        if (store_files.insert(f).second && modified_since(f, time)) return true;
  }
  return false;
}

}  // namespace hdc::jobs
