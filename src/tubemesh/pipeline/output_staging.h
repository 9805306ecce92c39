// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace tubemesh {

/// \brief A hidden folder inside OUTDIR where a run writes its files; `commit()` moves them into
/// OUTDIR, and destruction without commit deletes them, so OUTDIR never holds half a result.
/// On construction the earlier run's results are removed from OUTDIR (and staging folders that
/// dead runs left), so that whatever OUTDIR holds after the run, however it ends, is the run's.
class OutputStaging {
 public:
  /// `earlier_results`: every file and folder name a run may leave in OUTDIR.
  /// \throw IoError (stage "write") when OUTDIR cannot be created or written, or an earlier
  /// result cannot be removed
  OutputStaging(std::filesystem::path output_dir, const std::vector<std::string>& earlier_results);
  OutputStaging(const OutputStaging&) = delete;
  OutputStaging& operator=(const OutputStaging&) = delete;
  ~OutputStaging();

  /// \brief Where to write the file `name`; it is recorded for the commit.
  std::filesystem::path file(const std::string& name);
  /// \brief A folder `name` to write files into, created empty and recorded for the commit as one.
  std::filesystem::path folder(const std::string& name);
  /// \brief Moves every recorded file and folder into OUTDIR, replacing older ones.
  void commit();

 private:
  std::filesystem::path output_dir_;
  std::filesystem::path staging_dir_;
  std::vector<std::string> names_;
};

/// \brief Removes every staging folder of this process, and lets no commit start after it: for a
/// signal's handler thread, before the process exits.
void abandon_staging();

}  // namespace tubemesh
