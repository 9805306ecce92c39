// SPDX-License-Identifier: GPL-3.0-or-later
// VTK's XML readers allocate what a Piece announces before reading any data, so a tiny file that
// claims 10^12 points makes them ask for terabytes.  We read the tags (not the data) first.
#include "tubemesh/io/vtk_xml_checks.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "tubemesh/core/error.h"

namespace tubemesh {
namespace {

constexpr const char* kStage = "read";

/// The number in ` name="..."` of a tag, or nothing when the tag has no such attribute.
std::optional<long double> attribute(const std::string& tag, const std::string& name,
                                     const std::filesystem::path& path) {
  std::size_t pos = 0;
  while ((pos = tag.find(name + "=", pos)) != std::string::npos) {
    const bool word_start = pos > 0 && std::isspace(static_cast<unsigned char>(tag[pos - 1]));
    pos += name.size() + 1;
    if (!word_start) continue;
    if (pos >= tag.size() || (tag[pos] != '"' && tag[pos] != '\'')) break;
    const char* begin = tag.c_str() + pos + 1;
    char* end = nullptr;
    const long double value = std::strtold(begin, &end);
    if (end == begin || !(value >= 0))
      throw IoError(kStage,
                    path.string() + ": VTK XML attribute " + name + " is not a count ('" + tag.substr(pos, 24) + "')");
    return value;
  }
  return std::nullopt;
}

/// The first `count` bytes that base64 `text` (whitespace allowed) decodes to, fewer if it ends.
std::string base64_prefix(const std::string& text, std::size_t count) {
  std::string out;
  unsigned bits = 0;
  int have = 0;
  for (const char c : text) {
    if (out.size() >= count || c == '=' || c == '<') break;
    const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* at = c == '\0' ? nullptr : std::strchr(table, c);
    if (at == nullptr) continue;
    bits = (bits << 6) | static_cast<unsigned>(at - table);
    if ((have += 6) >= 8) out.push_back(static_cast<char>((bits >> (have -= 8)) & 0xff));
  }
  return out;
}

/// What the binary header of one data array announces: the byte count, or for compressed data
/// the block count and the block size, each of which VTK allocates for before reading on.
struct BinaryHeaders {
  std::size_t word = 4;  ///< header_type UInt32 or UInt64
  bool compressed = false;
  bool little_endian = true;
  std::uintmax_t size = 0;
  const std::filesystem::path* path = nullptr;

  std::uint64_t value(const std::string& bytes, std::size_t k) const {
    std::uint64_t v = 0;
    for (std::size_t b = 0; b < word; ++b) {
      const auto byte = static_cast<unsigned char>(bytes[k * word + (little_endian ? word - 1 - b : b)]);
      v = (v << 8) | byte;
    }
    return v;
  }
  void check(const std::string& bytes, const std::string& where) const {
    if (bytes.size() < (compressed ? 3 : 1) * word) return;  // VTK reports the short read itself
    const long double file = static_cast<long double>(size);
    const long double first = static_cast<long double>(value(bytes, 0));
    const bool fits = compressed ? first * static_cast<long double>(word) <= file &&
                                       first * static_cast<long double>(value(bytes, 1)) <= 1100 * file
                                 : first <= file;
    if (!fits)
      throw IoError(kStage, path->string() + ": VTK XML binary header of the " + where + " announces " +
                                std::to_string(static_cast<double>(first)) + (compressed ? " blocks" : " bytes") +
                                ", more than a file of " + std::to_string(size) + " bytes holds");
  }
};

}  // namespace

void check_vtk_xml_counts(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string text;
  long double bound = static_cast<long double>(size);
  long double piece_max = 0;
  auto check = [&](long double value, const std::string& what) {
    if (value > bound)
      throw IoError(kStage, path.string() + ": VTK XML " + what + " = " + std::to_string(static_cast<double>(value)) +
                                " cannot fit in a file of " + std::to_string(size) + " bytes (corrupt header?)");
  };
  BinaryHeaders headers;
  headers.size = size;
  headers.path = &path;
  std::vector<long double> appended_offsets;
  bool inline_binary = false;
  while (std::getline(in, text, '>')) {
    if (inline_binary) headers.check(base64_prefix(text, 3 * 8), "inline binary array");
    inline_binary = false;
    const auto open = text.rfind('<');
    if (open == std::string::npos) continue;
    const std::string tag = text.substr(open);
    if (tag.rfind("<AppendedData", 0) == 0) {
      const bool raw = tag.find("\"raw\"") != std::string::npos || tag.find("'raw'") != std::string::npos;
      in.ignore(static_cast<std::streamsize>(size), '_');
      const auto base = static_cast<long double>(in.tellg());
      for (const long double offset : appended_offsets) {
        if (base < 0 || base + offset >= static_cast<long double>(size)) continue;  // VTK reports it
        in.clear();
        in.seekg(static_cast<std::streamoff>(base + offset));
        std::string bytes(raw ? 3 * 8 : 32 + 8, '\0');
        in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        bytes.resize(static_cast<std::size_t>(in.gcount()));
        headers.check(raw ? bytes : base64_prefix(bytes, 3 * 8),
                      "appended array at offset " + std::to_string(static_cast<long long>(offset)));
      }
      return;  // data follows, no more tags to check
    }
    if (tag.rfind("<VTKFile", 0) == 0) {
      headers.compressed = tag.find("compressor=") != std::string::npos;
      headers.word = tag.find("UInt64") != std::string::npos ? 8 : 4;
      headers.little_endian = tag.find("BigEndian") == std::string::npos;
      if (headers.compressed) bound *= 1100;
    }
    if (tag.rfind("<Piece", 0) == 0) {
      piece_max = 0;
      for (const char* name :
           {"NumberOfPoints", "NumberOfCells", "NumberOfVerts", "NumberOfLines", "NumberOfStrips", "NumberOfPolys"}) {
        const auto value = attribute(tag, name, path);
        if (!value) continue;
        check(*value, name);
        piece_max = std::max(piece_max, *value);
      }
    }
    if (tag.rfind("<DataArray", 0) == 0) {
      const long double components = attribute(tag, "NumberOfComponents", path).value_or(1);
      check(components * std::max<long double>(piece_max, 1), "NumberOfComponents x piece size");
      if (const auto tuples = attribute(tag, "NumberOfTuples", path)) check(components * *tuples, "NumberOfTuples");
      const auto has = [&](const char* format) {
        return tag.find(std::string("\"") + format + "\"") != std::string::npos ||
               tag.find(std::string("'") + format + "'") != std::string::npos;
      };
      // VTK reads an array without a known format as appended data (at offset 0 when none is given).
      if (!has("ascii") && !has("binary")) appended_offsets.push_back(attribute(tag, "offset", path).value_or(0));
      inline_binary = has("binary") && tag.back() != '/';
    }
  }
}

}  // namespace tubemesh
