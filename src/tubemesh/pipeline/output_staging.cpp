// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/pipeline/output_staging.h"

#include <algorithm>

#include <unistd.h>

#include <fstream>

#include "tubemesh/core/error.h"

namespace tubemesh {

OutputStaging::OutputStaging(std::filesystem::path output_dir) : output_dir_(std::move(output_dir)) {
  std::error_code error;
  std::filesystem::create_directories(output_dir_, error);
  if (error || !std::filesystem::is_directory(output_dir_))
    throw IoError("write", output_dir_.string() + ": cannot create output folder" +
                               (error ? " (" + error.message() + ")" : " (a file of that name exists)"));
  staging_dir_ = output_dir_ / (".tubemesh-partial-" + std::to_string(::getpid()));
  std::filesystem::remove_all(staging_dir_, error);
  std::filesystem::create_directory(staging_dir_, error);
  const auto probe = staging_dir_ / ".probe";
  if (error || !std::ofstream(probe).good())
    throw IoError("write", output_dir_.string() + ": output folder is not writable" +
                               (error ? " (" + error.message() + ")" : ""));
  std::filesystem::remove(probe, error);
}

OutputStaging::~OutputStaging() {
  std::error_code ignored;
  std::filesystem::remove_all(staging_dir_, ignored);
}

std::filesystem::path OutputStaging::file(const std::string& name) {
  // A file written again (the centerline after a junction merge) is moved into place once.
  if (std::find(names_.begin(), names_.end(), name) == names_.end()) names_.push_back(name);
  return staging_dir_ / name;
}

std::filesystem::path OutputStaging::folder(const std::string& name) {
  const std::filesystem::path path = file(name);
  std::error_code error;
  std::filesystem::remove_all(path, error);
  std::filesystem::create_directories(path, error);
  if (error) throw IoError("write", path.string() + ": cannot create folder (" + error.message() + ")");
  return path;
}

void OutputStaging::commit() {
  for (const std::string& name : names_) {
    std::error_code error;
    if (std::filesystem::is_directory(output_dir_ / name, error))
      std::filesystem::remove_all(output_dir_ / name, error);
    std::filesystem::rename(staging_dir_ / name, output_dir_ / name, error);
    if (error)
      throw IoError("write", (output_dir_ / name).string() + ": cannot move result into place: " + error.message());
  }
}

}  // namespace tubemesh
