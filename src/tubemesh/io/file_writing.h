// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <charconv>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "tubemesh/core/error.h"

namespace tubemesh {

// What the writers share: files written whole or not at all, and numbers written fast.

/// Opens "<path>.part"; `commit()` checks the stream and renames it to `path`.
class PartFile {
 public:
  explicit PartFile(std::filesystem::path path) : path_(std::move(path)), part_(path_.string() + ".part") {
    out_.open(part_, std::ios::binary | std::ios::trunc);
    if (!out_) throw IoError("write", path_.string() + ": cannot open for writing");
  }
  PartFile(const PartFile&) = delete;
  PartFile& operator=(const PartFile&) = delete;
  ~PartFile() {
    if (!committed_) {
      out_.close();
      std::error_code ignored;
      std::filesystem::remove(part_, ignored);
    }
  }
  std::ofstream& stream() { return out_; }
  void commit() {
    out_.close();
    if (!out_) throw IoError("write", path_.string() + ": write failed (disk full?)");
    std::error_code error;
    std::filesystem::rename(part_, path_, error);
    if (error) throw IoError("write", path_.string() + ": cannot rename from .part: " + error.message());
    committed_ = true;
  }

 private:
  std::filesystem::path path_;
  std::filesystem::path part_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Numbers as text into a stream, fast: std::to_chars (for a double, the shortest text that reads
/// back to the same value), in blocks. A mesh of 400k hexes has millions of numbers, and the
/// stream's formatted output took most of a second for them.
class NumberWriter {
 public:
  explicit NumberWriter(std::ostream& out) : out_(out) {}
  NumberWriter(const NumberWriter&) = delete;
  NumberWriter& operator=(const NumberWriter&) = delete;
  ~NumberWriter() { flush(); }

  template <typename Number>
  NumberWriter& number(Number value) {
    reserve();
    const auto [end, error] = std::to_chars(buffer_ + used_, buffer_ + sizeof buffer_, value);
    used_ = static_cast<std::size_t>(end - buffer_);
    return *this;
  }
  /// At most `digits` significant digits (CalculiX reads fields of at most 20 characters).
  NumberWriter& number(double value, int digits) {
    reserve();
    const auto [end, error] =
        std::to_chars(buffer_ + used_, buffer_ + sizeof buffer_, value, std::chars_format::general, digits);
    used_ = static_cast<std::size_t>(end - buffer_);
    return *this;
  }
  NumberWriter& text(char c) {
    reserve();
    buffer_[used_++] = c;
    return *this;
  }
  NumberWriter& text(std::string_view s) {
    flush();
    out_.write(s.data(), static_cast<std::streamsize>(s.size()));
    return *this;
  }
  void flush() {
    out_.write(buffer_, static_cast<std::streamsize>(used_));
    used_ = 0;
  }

 private:
  void reserve() {
    if (used_ + 32 > sizeof buffer_) flush();  // 32: more than any number's text
  }
  std::ostream& out_;
  char buffer_[1 << 16];
  std::size_t used_ = 0;
};

}  // namespace tubemesh
