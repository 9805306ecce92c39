// SPDX-License-Identifier: GPL-3.0-or-later
// VTK's XML readers allocate what a Piece announces before reading any data, so a tiny file that
// claims 10^12 points makes them ask for terabytes.  We read the tags (not the data) first.
#include "tubemesh/io/vtk_xml_checks.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <zlib.h>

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

/// The encoded bytes of one data array: inline base64 text, or the file from the array's start
/// in the appended data (raw bytes or base64 characters).
struct EncodedArray {
  bool base64 = true;
  std::string text;               ///< inline: the base64 characters, white space removed
  std::ifstream* file = nullptr;  ///< appended: the file, the array starting at byte `start`
  std::uint64_t start = 0;
  std::uintmax_t size = 0;  ///< file size

  std::string chars(std::uint64_t at, std::uint64_t n) const {
    if (file == nullptr) return at < text.size() ? text.substr(at, n) : std::string();
    if (start + at >= size) return {};
    std::string out(static_cast<std::size_t>(std::min<std::uint64_t>(n, size - start - at)), '\0');
    file->clear();
    file->seekg(static_cast<std::streamoff>(start + at));
    file->read(out.data(), static_cast<std::streamsize>(out.size()));
    out.resize(static_cast<std::size_t>(file->gcount()));
    return out;
  }
  /// `n` decoded bytes from decoded offset `pos` of the stream starting at encoded offset `begin`
  /// (VTK encodes the header of compressed data as a base64 stream of its own).
  std::string decoded(std::uint64_t begin, std::uint64_t pos, std::uint64_t n) const {
    if (!base64) return chars(begin + pos, n);
    const std::string encoded = chars(begin + pos / 3 * 4, (pos % 3 + n + 2) / 3 * 4);
    const std::string bytes = base64_prefix(encoded, static_cast<std::size_t>(pos % 3 + n));
    return bytes.size() > pos % 3 ? bytes.substr(pos % 3) : std::string();
  }
};

/// An integer of `bytes` bytes in `data` at `at`.
long double integer(const std::string& data, std::size_t at, std::size_t bytes, bool little_endian, bool is_signed) {
  std::uint64_t v = 0;
  for (std::size_t b = 0; b < bytes; ++b)
    v = (v << 8) | static_cast<unsigned char>(data[at + (little_endian ? bytes - 1 - b : b)]);
  const int shift = static_cast<int>(64 - 8 * bytes);
  return is_signed ? static_cast<long double>(static_cast<std::int64_t>(v << shift) >> shift)
                   : static_cast<long double>(v);
}

/// Value `index` of an integer data array (`bytes` bytes each), decoding only the zlib block that
/// holds it; nothing when it cannot be decoded (VTK then fails on it as well).
std::optional<long double> array_value(const BinaryHeaders& h, const EncodedArray& a, std::uint64_t index,
                                       std::size_t bytes, bool is_signed) {
  const std::uint64_t at = index * bytes;
  std::string data;
  std::uint64_t within = 0;
  if (!h.compressed) {
    const std::string head = a.decoded(0, 0, h.word);
    if (head.size() < h.word || h.value(head, 0) < at + bytes) return std::nullopt;
    data = a.decoded(0, h.word + at, bytes);
  } else {
    const std::string head = a.decoded(0, 0, 3 * h.word);
    if (head.size() < 3 * h.word) return std::nullopt;
    const std::uint64_t blocks = h.value(head, 0), block = h.value(head, 1), last = h.value(head, 2);
    if (block == 0 || at / block >= blocks || blocks * h.word > h.size) return std::nullopt;
    const std::uint64_t wanted = at / block;
    within = at % block;
    const std::size_t header_bytes = static_cast<std::size_t>((3 + blocks) * h.word);
    const std::string sizes = a.decoded(0, 0, header_bytes);
    if (sizes.size() < header_bytes) return std::nullopt;
    std::uint64_t packed_at = 0;
    for (std::size_t k = 0; k < wanted && packed_at <= h.size; ++k) packed_at += h.value(sizes, 3 + k);
    const std::uint64_t packed_size = h.value(sizes, 3 + wanted);
    if (packed_at > h.size || packed_size > h.size) return std::nullopt;
    uLongf unpacked_size = static_cast<uLongf>(wanted + 1 == blocks && last != 0 ? last : block);
    if (within + bytes > unpacked_size || unpacked_size > 1100 * packed_size + 64) return std::nullopt;
    const std::uint64_t data_begin = a.base64 ? (header_bytes + 2) / 3 * 4 : header_bytes;
    const std::string packed = a.decoded(data_begin, packed_at, packed_size);
    data.assign(unpacked_size, '\0');
    if (uncompress(reinterpret_cast<Bytef*>(data.data()), &unpacked_size, reinterpret_cast<const Bytef*>(packed.data()),
                   static_cast<uLong>(packed.size())) != Z_OK)
      return std::nullopt;
    data.resize(unpacked_size);
  }
  if (data.size() < within + bytes) return std::nullopt;
  return integer(data, static_cast<std::size_t>(within), bytes, h.little_endian, is_signed);
}

/// An `offsets` array of a cell block: VTK sizes the connectivity array from its value number
/// `cells` (the offsets are where each cell ends), read from the data, not from a header.
struct OffsetsArray {
  std::string format;  ///< "ascii", "binary" or "appended"
  std::size_t bytes = 8;
  bool is_signed = true;
  long double cells = 0;
  long double offset = 0;  ///< appended: where in the appended data
};

}  // namespace

void check_vtk_xml_counts(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string text;
  long double bound = static_cast<long double>(size);
  std::vector<std::pair<std::string, long double>> piece;  // the NumberOf* of the current Piece
  long double piece_max = 0, block_cells = 0;
  auto check = [&](long double value, const std::string& what) {
    if (value > bound || !(value >= 0))
      throw IoError(kStage, path.string() + ": VTK XML " + what + " = " + std::to_string(static_cast<double>(value)) +
                                " cannot fit in a file of " + std::to_string(size) + " bytes (corrupt header?)");
  };
  auto check_offset = [&](std::optional<long double> value) {
    if (value) check(*value, "last cell offset (connectivity size)");
  };
  BinaryHeaders headers;
  headers.size = size;
  headers.path = &path;
  std::vector<long double> appended_offsets;
  std::vector<OffsetsArray> appended_cells;
  std::optional<OffsetsArray> inline_offsets;  // its data is the text up to the next tag
  bool inline_binary = false;
  while (std::getline(in, text, '>')) {
    if (inline_binary) headers.check(base64_prefix(text, 3 * 8), "inline binary array");
    inline_binary = false;
    if (inline_offsets) {
      const std::string content = text.substr(0, text.find('<'));
      if (inline_offsets->format == "ascii") {
        std::istringstream values(content);
        std::string value;
        for (long double k = 0; k < inline_offsets->cells && values >> value; ++k) {
        }
        if (values) check_offset(std::strtold(value.c_str(), nullptr));
      } else {
        EncodedArray array;
        std::remove_copy_if(content.begin(), content.end(), std::back_inserter(array.text),
                            [](unsigned char c) { return std::isspace(c); });
        check_offset(array_value(headers, array, static_cast<std::uint64_t>(inline_offsets->cells - 1),
                                 inline_offsets->bytes, inline_offsets->is_signed));
      }
      inline_offsets.reset();
    }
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
      for (const OffsetsArray& cells : appended_cells) {
        if (base < 0 || base + cells.offset >= static_cast<long double>(size)) continue;
        EncodedArray array;
        array.base64 = !raw;
        array.file = &in;
        array.start = static_cast<std::uint64_t>(base + cells.offset);
        array.size = size;
        check_offset(
            array_value(headers, array, static_cast<std::uint64_t>(cells.cells - 1), cells.bytes, cells.is_signed));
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
      piece.clear();
      for (const char* name :
           {"NumberOfPoints", "NumberOfCells", "NumberOfVerts", "NumberOfLines", "NumberOfStrips", "NumberOfPolys"}) {
        const auto value = attribute(tag, name, path);
        if (!value) continue;
        check(*value, name);
        piece_max = std::max(piece_max, *value);
        piece.emplace_back(name, *value);
      }
    }
    // The cell count of the block whose offsets follow (<Cells> of a .vtu, <Polys> etc. of a .vtp).
    for (const char* block : {"Cells", "Verts", "Lines", "Strips", "Polys"})
      if (tag.rfind(std::string("<") + block, 0) == 0) {
        block_cells = 0;
        for (const auto& [name, value] : piece)
          if (name == std::string("NumberOf") + block) block_cells = value;
      }
    if (tag.rfind("<DataArray", 0) == 0) {
      const long double components = attribute(tag, "NumberOfComponents", path).value_or(1);
      check(components * std::max<long double>(piece_max, 1), "NumberOfComponents x piece size");
      if (const auto tuples = attribute(tag, "NumberOfTuples", path)) check(components * *tuples, "NumberOfTuples");
      const auto has = [&](const std::string& value) {
        return tag.find("\"" + value + "\"") != std::string::npos || tag.find("'" + value + "'") != std::string::npos;
      };
      // VTK reads an array without a known format as appended data (at offset 0 when none is given).
      const bool appended = !has("ascii") && !has("binary");
      if (appended) appended_offsets.push_back(attribute(tag, "offset", path).value_or(0));
      inline_binary = has("binary") && tag.back() != '/';
      if (tag.find("Name=") != std::string::npos && has("offsets") && block_cells >= 1) {
        OffsetsArray cells;
        cells.format = appended ? "appended" : has("ascii") ? "ascii" : "binary";
        cells.cells = block_cells;
        cells.offset = appended ? appended_offsets.back() : 0;
        bool integer = false;
        for (const char* type : {"Int8", "Int16", "Int32", "Int64", "UInt8", "UInt16", "UInt32", "UInt64"})
          if (has(type)) {
            integer = true;
            cells.is_signed = type[0] == 'I';
            cells.bytes = static_cast<std::size_t>(std::atoi(type + (cells.is_signed ? 3 : 4))) / 8;
          }
        if (!integer) throw IoError(kStage, path.string() + ": VTK XML cell offsets are not of an integer type");
        if (appended)
          appended_cells.push_back(cells);
        else if (tag.back() != '/')
          inline_offsets = cells;
      }
    }
  }
}

}  // namespace tubemesh
