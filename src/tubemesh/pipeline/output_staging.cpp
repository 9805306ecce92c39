// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/pipeline/output_staging.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <fstream>
#include <mutex>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

constexpr const char* kStagingPrefix = ".tubemesh-partial-";

// The live staging folders, for abandon_staging; held while a commit moves files.
std::mutex& registry_mutex() {
  static std::mutex mutex;
  return mutex;
}
std::vector<std::filesystem::path>& registry() {
  static std::vector<std::filesystem::path> folders;
  return folders;
}

/// Removes the staging folders in `output_dir` whose process is gone (a run killed by SIGKILL).
void remove_dead_staging(const std::filesystem::path& output_dir) {
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(output_dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kStagingPrefix, 0) != 0) continue;
    const std::string pid = name.substr(std::string(kStagingPrefix).size());
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) == 0 || errno == EPERM) continue;  // alive
    std::error_code ignored;
    std::filesystem::remove_all(entry.path(), ignored);
  }
}

}  // namespace

void abandon_staging() {
  registry_mutex().lock();  // never released: the process exits
  for (const auto& folder : registry()) {
    std::error_code ignored;
    std::filesystem::remove_all(folder, ignored);
  }
}

OutputStaging::OutputStaging(std::filesystem::path output_dir, const std::vector<std::string>& earlier_results)
    : output_dir_(std::move(output_dir)) {
  std::error_code error;
  std::filesystem::create_directories(output_dir_, error);
  if (error || !std::filesystem::is_directory(output_dir_))
    throw IoError("write", output_dir_.string() + ": cannot create output folder" +
                               (error ? " (" + error.message() + ")" : " (a file of that name exists)"));
  remove_dead_staging(output_dir_);
  for (const std::string& name : earlier_results) {
    std::filesystem::remove_all(output_dir_ / name, error);
    if (error)
      throw IoError("write", (output_dir_ / name).string() + ": cannot remove the earlier run's result (" +
                                 error.message() + ")");
  }
  staging_dir_ = output_dir_ / (kStagingPrefix + std::to_string(::getpid()));
  std::filesystem::remove_all(staging_dir_, error);
  std::filesystem::create_directory(staging_dir_, error);
  const auto probe = staging_dir_ / ".probe";
  if (error || !std::ofstream(probe).good()) {
    std::error_code ignored;
    std::filesystem::remove_all(staging_dir_, ignored);
    throw IoError("write", output_dir_.string() + ": output folder is not writable" +
                               (error ? " (" + error.message() + ")" : ""));
  }
  std::filesystem::remove(probe, error);
  const std::lock_guard<std::mutex> lock(registry_mutex());
  registry().push_back(staging_dir_);
}

OutputStaging::~OutputStaging() {
  const std::lock_guard<std::mutex> lock(registry_mutex());
  std::error_code ignored;
  std::filesystem::remove_all(staging_dir_, ignored);
  auto& folders = registry();
  folders.erase(std::remove(folders.begin(), folders.end(), staging_dir_), folders.end());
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
  const std::lock_guard<std::mutex> lock(registry_mutex());  // a signal's cleanup waits for it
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
