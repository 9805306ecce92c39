// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/io/vtk_messages.h"

#include <vtkLogger.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOutputWindow.h>

#include <algorithm>
#include <cctype>
#include <mutex>

namespace tubemesh {
namespace {

class CapturingOutputWindow : public vtkOutputWindow {
 public:
  static CapturingOutputWindow* New();
  vtkTypeMacro(CapturingOutputWindow, vtkOutputWindow);
  void DisplayText(const char* text) override {
    const std::lock_guard lock(mutex_);
    if (text != nullptr && first_message_.empty()) first_message_ = text;
  }
  std::string take() {
    const std::lock_guard lock(mutex_);
    return std::exchange(first_message_, {});
  }

 private:
  std::mutex mutex_;
  std::string first_message_;
};
vtkStandardNewMacro(CapturingOutputWindow)

    /// A VTK message as one printable line, without VTK's "ERROR: In file, line N\nvtkClass (0x...): " prefix.
    std::string tidy(std::string text) {
  if (const auto pos = text.find("): "); pos != std::string::npos) text = text.substr(pos + 3);
  text.erase(std::remove(text.begin(), text.end(), '\r'), text.end());
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  // A message may quote the file's bytes; keep the error one printable line.
  for (char& c : text)
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  if (text.size() > 200) text = text.substr(0, 200) + "...";
  return text;
}

}  // namespace

std::string take_vtk_message() {
  static vtkNew<CapturingOutputWindow> window;
  static const bool installed = [] {
    vtkOutputWindow::SetInstance(window);
    vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);  // VTK 9 also logs errors directly
    return true;
  }();
  (void)installed;
  return tidy(window->take());
}

}  // namespace tubemesh
