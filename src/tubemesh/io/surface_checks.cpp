// SPDX-License-Identifier: GPL-3.0-or-later
// Pre-checks of surface files, run before a third-party reader sees them.  VTK's and CGAL's
// readers trust counts, indices and sizes that a truncated or hostile file can set to anything;
// each check here refuses, with an IoError naming the problem, what the fuzzers showed makes a
// reader crash, read out of bounds or allocate wildly (see fuzz/README.md).
#include "tubemesh/io/surface_checks.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <optional>
#include <sstream>
#include <vector>

#include "tubemesh/core/error.h"

namespace tubemesh::detail {
namespace {

constexpr const char* kStage = "read";

}  // namespace

std::string read_prefix(const std::filesystem::path& path, std::size_t count) {
  std::ifstream in(path, std::ios::binary);
  std::string prefix(count, '\0');
  in.read(prefix.data(), static_cast<std::streamsize>(count));
  prefix.resize(static_cast<std::size_t>(in.gcount()));
  return prefix;
}

/// Binary STL is exactly 84 + 50 n bytes; anything else must be ASCII ("solid ... facet").
void check_stl(const std::filesystem::path& path, std::uintmax_t size) {
  const std::string head = read_prefix(path, 84);
  if (head.size() == 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, head.data() + 80, 4);
    if (size == 84 + 50ULL * count) return;
  }
  const std::string text = read_prefix(path, 4096);
  // VTK picks ASCII or binary itself, from the share of non-text bytes in the first 256: a
  // "solid ... facet" file with binary bytes there would be read as binary with an unchecked count.
  const bool text_head =
      std::all_of(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(256, text.size())),
                  [](unsigned char c) { return (c >= 0x20 && c <= 0x7f) || c == '\n' || c == '\r' || c == '\t'; });
  const bool ascii =
      text_head && text.rfind("solid", 0) == 0 && (text.find("facet") != std::string::npos || size < 4096);
  if (ascii) return;
  if (head.size() < 84)
    throw IoError(kStage, path.string() + ": not an STL file: " + std::to_string(size) +
                              " bytes, shorter than a binary STL header (84 bytes) and not ASCII STL");
  std::uint32_t count = 0;
  std::memcpy(&count, head.data() + 80, 4);
  throw IoError(kStage, path.string() + ": truncated or corrupt binary STL: header announces " + std::to_string(count) +
                            " triangles (" + std::to_string(84 + 50ULL * count) + " bytes), file has " +
                            std::to_string(size) + " bytes");
}

/// OFF header counts must be plausible for the file size before CGAL reserves memory for them.
void check_off(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path);
  std::string word;
  in >> word;
  // [ST][C][N][4]OFF, as CGAL reads them; anything else makes CGAL and us disagree on the counts.
  const bool magic = word.size() >= 3 && word.compare(word.size() - 3, 3, "OFF") == 0 &&
                     word.find_first_not_of("STCN4") == word.size() - 3;
  if (!magic)
    throw IoError(kStage, path.string() + ": not an OFF file or an unsupported variant (first word '" +
                              word.substr(0, 20) + "')");
  // CGAL 5.5 indexes past the numbers of a COFF line whose colour is cut short.
  if (word.find('C') != std::string::npos)
    throw IoError(kStage, path.string() + ": coloured OFF ('" + word + "') is not read; save it as plain OFF");
  std::string line;
  std::streampos after_magic = in.tellg();
  std::getline(in, line);
  const bool binary = line.find("BINARY") != std::string::npos;
  if (!binary) in.seekg(after_magic);
  long long vertices = -1;
  long long faces = -1;
  while (std::getline(in, line)) {
    const auto start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    // Exactly "vertices faces [edges]": CGAL would read what follows as the first face.
    std::istringstream counts(line.substr(0, line.find('#')));
    const bool read = static_cast<bool>(counts >> vertices >> faces);
    std::vector<std::string> extra;
    for (std::string w; counts >> w;) extra.push_back(w);
    const bool edges =
        extra.empty() || (extra.size() == 1 && extra[0].find_first_not_of("0123456789") == std::string::npos);
    if (!read || !edges) vertices = -1;
    break;
  }
  // Every vertex takes at least "0 0 0\n" (6 bytes), every face "3 0 1 2\n" (8 bytes).
  if (vertices < 0 || faces < 0 || 6.0 * vertices + 8.0 * faces > static_cast<double>(size))
    throw IoError(kStage, path.string() + ": malformed OFF header: " + std::to_string(vertices) + " vertices and " +
                              std::to_string(faces) + " faces cannot fit in " + std::to_string(size) + " bytes");
  if (binary) return;
  // CGAL reads a face line as doubles and casts them to std::size_t, which is undefined for a
  // negative or huge value: check them first (one vertex, then one face, per data line).
  long long data_line = 0;
  while (std::getline(in, line) && data_line < vertices + faces) {
    line = line.substr(0, line.find('#'));
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (data_line++ < vertices) continue;
    std::istringstream numbers(line);
    std::vector<double> entries;
    for (double d = 0; numbers >> d;) entries.push_back(d);
    const double corners = entries.empty() ? -1 : entries[0];
    bool valid = corners >= 0 && corners == std::floor(corners) && corners < static_cast<double>(entries.size());
    for (std::size_t k = 1; valid && k <= static_cast<std::size_t>(corners); ++k)
      valid = entries[k] >= 0 && entries[k] < static_cast<double>(vertices);
    if (!valid)
      throw IoError(kStage, path.string() + ": OFF face " + std::to_string(data_line - vertices - 1) + " ('" +
                                line.substr(0, 40) + "') is not a corner count followed by indices below " +
                                std::to_string(vertices));
  }
}

/// Every index of an OBJ face, line or point element ("v", "v/vt", "v//vn", "v/vt/vn", negative =
/// relative) must name a v / vt / vn defined before it: vtkOBJReader 9.1 does not check the vt
/// and vn indices and corrupts memory on "f 4/4" with no texture coordinates.
void check_obj(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line, more;
  long long defined[3] = {0, 0, 0};  // v, vt, vn so far
  static const char* kinds[3] = {"vertex", "texture coordinate", "normal"};
  for (long long number = 1; std::getline(in, line); ++number) {
    while (!line.empty() && (line.back() == '\r' || line.back() == '\\') && std::getline(in, more)) {
      if (line.back() == '\r') line.pop_back();
      if (line.empty() || line.back() != '\\') break;
      line.back() = ' ';
      line += more;
    }
    std::istringstream words(line);
    std::string key, word;
    words >> key;
    if (key == "v")
      ++defined[0];
    else if (key == "vt")
      ++defined[1];
    else if (key == "vn")
      ++defined[2];
    if (key != "f" && key != "l" && key != "p") continue;
    // vtkOBJReader 9.1 takes the form of the first corner for all of them and dereferences
    // missing texture coordinates or normals when a later corner has another form.
    std::string first_form;
    while (words >> word) {
      std::string form;
      for (std::size_t at = 0, end = 0; at <= word.size(); at = end + 1) {
        end = std::min(word.find('/', at), word.size());
        form += end > at ? "n" : "-";
      }
      if (form != "n" && form != "nn" && form != "n-n" && form != "nnn")
        throw IoError(kStage, path.string() + ": line " + std::to_string(number) + ": malformed index '" +
                                  word.substr(0, 20) + "' (v, v/vt, v//vn or v/vt/vn)");
      if (first_form.empty()) first_form = form;
      if (form != first_form)
        throw IoError(kStage, path.string() + ": line " + std::to_string(number) + " mixes index forms ('" +
                                  word.substr(0, 20) + "' after a corner of another form)");
      std::size_t start = 0;
      for (int k = 0; k < 3 && start <= word.size(); ++k) {
        const std::size_t slash = std::min(word.find('/', start), word.size());
        const std::string part = word.substr(start, slash - start);
        start = slash + 1;
        if (part.empty()) continue;
        char* end = nullptr;
        const long long index = std::strtoll(part.c_str(), &end, 10);
        if (end == part.c_str()) continue;  // not a number: VTK reports it
        if (index == 0 || index > defined[k] || index < -defined[k])
          throw IoError(kStage, path.string() + ": line " + std::to_string(number) + " refers to " + kinds[k] + " " +
                                    std::to_string(index) + " but " + std::to_string(defined[k]) +
                                    " are defined before it");
        if (slash == word.size()) break;
      }
    }
  }
}

/// Bytes one PLY value of `type` takes in a binary file (1 for a type we do not know).
std::size_t ply_type_size(const std::string& type) {
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32")
    return 4;
  if (type == "double" || type == "float64") return 8;
  return 1;
}

/// One property of a PLY element, as the header declares it.
struct PlyProperty {
  bool list = false;
  std::string count_type;  ///< type of a list's length
  std::string type;        ///< type of the value, or of a list's items
  std::string name;
};

struct PlyElement {
  std::string name;
  long double count = 0;
  std::vector<PlyProperty> properties;
};

/// Reads one PLY value of `type` from a binary body; nothing at the end of the file.
std::optional<long double> ply_binary_value(std::istream& in, const std::string& type, bool big_endian) {
  const std::size_t bytes = ply_type_size(type);
  unsigned char raw[8] = {};
  if (!in.read(reinterpret_cast<char*>(raw), static_cast<std::streamsize>(bytes))) return std::nullopt;
  if (big_endian) std::reverse(raw, raw + bytes);  // now little-endian, as on the host
  auto as = [&raw](auto value) {
    std::memcpy(&value, raw, sizeof(value));
    return static_cast<long double>(value);
  };
  if (type == "char" || type == "int8") return as(std::int8_t{});
  if (type == "uchar" || type == "uint8") return as(std::uint8_t{});
  if (type == "short" || type == "int16") return as(std::int16_t{});
  if (type == "ushort" || type == "uint16") return as(std::uint16_t{});
  if (type == "int" || type == "int32") return as(std::int32_t{});
  if (type == "uint" || type == "uint32") return as(std::uint32_t{});
  if (type == "float" || type == "float32") return as(float{});
  return as(double{});
}

/// Walks the PLY body element by element, as vtkPLY reads it, and checks every face's vertex
/// indices: vtkPLYReader 9.1 reads the point of an out-of-range index before anyone can check it
/// (SEGV), and its ASCII reader indexes past the words of a line that is cut short.
void check_ply_body(std::istream& in, const std::filesystem::path& path, const std::vector<PlyElement>& elements,
                    bool binary, bool big_endian) {
  long double vertices = 0;
  for (const PlyElement& e : elements)
    if (e.name == "vertex") vertices = e.count;
  auto fail = [&](const std::string& what) { throw IoError(kStage, path.string() + ": PLY body: " + what); };
  std::string line;
  std::vector<std::string> words;
  for (const PlyElement& e : elements) {
    for (long double k = 0; k < e.count; ++k) {
      std::size_t word = 0;
      if (!binary) {
        // vtkPLY reads one ASCII element per line, through a 4096-byte buffer, and splits it at
        // spaces and tabs only; a NUL or 0xff byte ends its view of the line early, so that it
        // takes a word past the end.  Only plain text is let through.
        const bool text =
            std::getline(in, line) && line.size() <= 4000 && std::all_of(line.begin(), line.end(), [](unsigned char c) {
              return (c >= 0x20 && c < 0x7f) || c == '\t' || c == '\r';
            });
        if (!text) fail("element " + e.name + " line missing, too long or not plain text");
        std::replace(line.begin(), line.end(), '\t', ' ');
        words.clear();
        for (std::size_t at = 0, end; (at = line.find_first_not_of(' ', at)) != std::string::npos; at = end)
          words.push_back(line.substr(at, (end = std::min(line.find(' ', at), line.size())) - at));
        // vtkPLYReader 9.1 crashes on some words that are not numbers ("vertex_index"): numbers only.
        const bool numbers = std::all_of(words.begin(), words.end(), [](const std::string& w) {
          char* end = nullptr;
          std::strtold(w.c_str(), &end);
          return w == "\r" || (end != w.c_str() && (*end == '\0' || (*end == '\r' && end[1] == '\0')));
        });
        if (!numbers) fail("element " + e.name + " has a value that is not a number: '" + line.substr(0, 40) + "'");
      }
      auto next = [&](const std::string& type) -> long double {
        if (binary) {
          const auto value = ply_binary_value(in, type, big_endian);
          if (!value) fail("truncated in element " + e.name);
          return *value;
        }
        if (word >= words.size()) fail("element " + e.name + " has a line with too few values");
        return std::strtold(words[word++].c_str(), nullptr);
      };
      for (const PlyProperty& p : e.properties) {
        if (!p.list) {
          next(p.type);
          continue;
        }
        const long double length = next(p.count_type);
        if (!(length >= 0) || length != std::floor(length) || length > 1e6)
          fail("element " + e.name + " has a list of length " + std::to_string(static_cast<double>(length)));
        const bool indices = e.name == "face" && (p.name == "vertex_indices" || p.name == "vertex_index");
        for (long double i = 0; i < length; ++i) {
          const long double index = next(p.type);
          if (indices && !(index >= 0 && index < vertices && index == std::floor(index)))
            fail("face refers to vertex " + std::to_string(static_cast<double>(index)) + " but the file has " +
                 std::to_string(static_cast<long long>(vertices)) + " vertices");
        }
      }
    }
  }
}

/// PLY element counts must fit in the file before vtkPLY allocates for them (when that fails it
/// also leaks its state).  An ASCII value takes at least 2 bytes ("0 "), a binary one its size.
/// Then the body is walked (check_ply_body).
void check_ply(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  bool binary = false, format = false, big_endian = false;
  long double needed = 0, count = 0, bytes = 0;
  std::uintmax_t header = 0;
  std::string element, have;  // `have`: "x", "y", "z" of vertex and "l" of face seen
  std::vector<PlyElement> elements;
  while (std::getline(in, line)) {
    header += line.size() + 1;
    // vtkPLY does not take a blank line for a header line, and then starts the body elsewhere.
    if (line.find_first_not_of(" \t\r") == std::string::npos)
      throw IoError(kStage, path.string() + ": blank line in the PLY header");
    // vtkPLY splits header lines at spaces only, and a control byte (NUL, 0xff, ...) derails it.
    if (std::any_of(line.begin(), line.end(),
                    [](unsigned char c) { return (c < 0x20 && c != '\t' && c != '\r') || c == 0x7f || c == 0xff; }))
      throw IoError(kStage, path.string() + ": PLY header line with control bytes '" + line.substr(0, 40) + "'");
    std::istringstream words(line);
    std::string word, type;
    words >> word;
    if (word == "format") {
      words >> type;
      format = type == "ascii" || type == "binary_little_endian" || type == "binary_big_endian";
      binary = type != "ascii";
      big_endian = type == "binary_big_endian";
    } else if (word == "element") {
      needed += count * std::max<long double>(bytes, 1);
      words >> element >> count;
      if (!words || !(count >= 0) || count != std::floor(count))
        throw IoError(kStage, path.string() + ": malformed PLY header line '" + line.substr(0, 60) + "'");
      // vtkPLY 9.1 frees the state of a repeated element, or of one without properties, twice.
      if (!elements.empty() && elements.back().properties.empty())
        throw IoError(kStage,
                      path.string() + ": PLY element '" + elements.back().name.substr(0, 40) + "' has no properties");
      if (std::any_of(elements.begin(), elements.end(), [&](const PlyElement& e) { return e.name == element; }))
        throw IoError(kStage, path.string() + ": PLY header repeats element '" + element.substr(0, 40) + "'");
      elements.push_back({element, count, {}});
      bytes = 0;
    } else if (word == "property") {
      words >> type;
      const bool list = type == "list";
      std::string item = type;
      if (list) words >> type >> item;  // a list takes at least its length
      words >> word;
      static const std::vector<std::string> known = {"char",  "uchar",  "short",   "ushort", "int",   "uint",
                                                     "float", "double", "int8",    "uint8",  "int16", "uint16",
                                                     "int32", "uint32", "float32", "float64"};
      // vtkPLY 9.1 reads past its tables on an unknown type or a property line cut short.
      if (!words || elements.empty() || std::find(known.begin(), known.end(), type) == known.end() ||
          std::find(known.begin(), known.end(), item) == known.end())
        throw IoError(kStage, path.string() + ": malformed PLY property line '" + line.substr(0, 60) + "'");
      const auto& properties = elements.back().properties;
      if (std::any_of(properties.begin(), properties.end(), [&](const PlyProperty& p) { return p.name == word; }))
        throw IoError(kStage, path.string() + ": PLY header repeats property '" + word.substr(0, 40) + "'");
      elements.back().properties.push_back({list, type, item, word});
      bytes += binary ? static_cast<long double>(ply_type_size(type)) : 2;
      if (element == "vertex" && !list && (word == "x" || word == "y" || word == "z")) {
        // CGAL's PLY reader takes coordinates only as float or double (it dereferences null otherwise).
        if (type != "float" && type != "double" && type != "float32" && type != "float64")
          throw IoError(kStage, path.string() + ": PLY vertex coordinate '" + word + "' is of type " + type +
                                    "; only float or double coordinates are read");
        have += word;
      }
      // vtkPLYReader 9.1 reads an uninitialised length when the face list has another name.
      if (element == "face" && list && (word == "vertex_indices" || word == "vertex_index")) have += "l";
    } else if (word == "end_header") {
      needed += count * std::max<long double>(bytes, 1);
      // vtkPLYReader 9.1 dereferences missing elements and properties instead of reporting them.
      std::sort(have.begin(), have.end());
      have.erase(std::unique(have.begin(), have.end()), have.end());
      if (!format || have != "lxyz" || elements.back().properties.empty())
        throw IoError(kStage, path.string() +
                                  ": PLY header needs a format line (ascii, binary_little_endian or "
                                  "binary_big_endian), element vertex with properties x y z and element face with "
                                  "a list property vertex_indices");
      if (needed > static_cast<long double>(size - std::min(size, header)))
        throw IoError(kStage, path.string() + ": PLY header announces elements needing at least " +
                                  std::to_string(static_cast<double>(needed)) + " bytes, file has " +
                                  std::to_string(size) + " bytes (truncated or corrupt)");
      check_ply_body(in, path, elements, binary, big_endian);
      return;
    }
  }
  throw IoError(kStage, path.string() + ": PLY header has no end_header");
}

/// How many values a legacy VTK keyword line announces (0 for other lines); `tuples` is the count
/// of the current POINT_DATA / CELL_DATA section.
long double legacy_vtk_values(const std::string& line, long double& tuples) {
  std::istringstream words(line);
  std::string key, word;
  words >> key;
  // vtkDataReader lower-cases a keyword and compares its first letters only ("FIELDxyz" is FIELD).
  std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::toupper(c); });
  for (const char* known : {"POINT_DATA", "CELL_DATA", "POINTS", "VERTICES", "LINES", "POLYGONS", "TRIANGLE_STRIPS",
                            "SCALARS", "VECTORS", "NORMALS", "TENSORS6", "TENSORS", "TEXTURE_COORDINATES",
                            "COLOR_SCALARS", "GLOBAL_IDS", "PEDIGREE_IDS", "LOOKUP_TABLE", "FIELD", "INFORMATION"})
    if (key.rfind(known, 0) == 0) {
      key = known;
      break;
    }
  std::vector<std::string> rest;
  while (rest.size() < 4 && words >> word) rest.push_back(word);
  auto number = [&](std::size_t i) -> long double {
    if (i >= rest.size()) return 1;
    char* end = nullptr;
    const long double value = std::strtold(rest[i].c_str(), &end);
    return end == rest[i].c_str() ? 0 : std::fabs(value);
  };
  static const std::vector<std::string> types = {
      "bit",          "unsigned_char", "char",          "short",      "unsigned_short", "int",
      "unsigned_int", "long",          "unsigned_long", "float",      "double",         "vtkIdType",
      "vtktypeint64", "vtktypeuint64", "string",        "utf8_string"};
  auto count = [&](std::size_t i) {
    return i < rest.size() && rest[i].find_first_not_of("0123456789") == std::string::npos;
  };
  // vtkPolyDataReader 9.1 goes on reading after a malformed section and dereferences null.
  if ((key == "POINTS" &&
       !(count(0) && rest.size() > 1 && std::find(types.begin(), types.end(), rest[1]) != types.end())) ||
      ((key == "VERTICES" || key == "LINES" || key == "POLYGONS" || key == "TRIANGLE_STRIPS") &&
       !(count(0) && count(1))))
    return -1;
  if (key == "POINTS") return 3 * number(0);
  if (key == "VERTICES" || key == "LINES" || key == "POLYGONS" || key == "TRIANGLE_STRIPS")
    return std::max(number(0), number(1));
  if (key == "POINT_DATA" || key == "CELL_DATA") return tuples = number(0);
  if (key == "SCALARS") return tuples * (rest.size() > 2 ? number(2) : 1);
  if (key == "VECTORS" || key == "NORMALS") return 3 * tuples;
  if (key == "TENSORS" || key == "TENSORS6") return 9 * tuples;
  if (key == "TEXTURE_COORDINATES" || key == "COLOR_SCALARS") return tuples * number(1);
  if (key == "GLOBAL_IDS" || key == "PEDIGREE_IDS") return tuples;
  if (key == "LOOKUP_TABLE") return rest.size() > 1 ? 4 * number(1) : 0;
  if (key == "FIELD") return number(1);
  if (key == "INFORMATION") return number(0);
  // A FIELD array header: "name components tuples type".
  if (rest.size() == 3 && std::find(types.begin(), types.end(), rest[2]) != types.end()) return number(0) * number(1);
  return 0;
}

/// Reads a legacy VTK body the way vtkDataReader does: words separated by white space; in a
/// BINARY file the values of a section start on the line after its keyword and are big-endian.
class LegacyVtkScanner {
 public:
  LegacyVtkScanner(const std::filesystem::path& path, std::string text, bool binary)
      : path_(path), text_(std::move(text)), binary_(binary) {}

  /// The next word, lower-cased; empty at the end of the file.
  std::string word() {
    while (at_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[at_]))) ++at_;
    const std::size_t start = at_;
    while (at_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[at_]))) ++at_;
    std::string w = text_.substr(start, at_ - start);
    std::transform(w.begin(), w.end(), w.begin(), [](unsigned char c) { return std::tolower(c); });
    return w;
  }

  /// Skips a METADATA block: the rest of its line, then lines up to and including an empty one.
  void skip_metadata() {
    std::size_t end = text_.find('\n', at_);
    while (end != std::string::npos) {
      at_ = end + 1;
      end = text_.find('\n', at_);
      const std::size_t stop = end == std::string::npos ? text_.size() : end;
      if (text_.find_first_not_of(" \t\r", at_) >= stop) break;
    }
    at_ = end == std::string::npos ? text_.size() : end + 1;
  }

  /// Reads `count` values of legacy type `type`; passes each to `use` when it is not null.
  /// Integer values only when `use` is given (cell sections).
  void values(long double count, const std::string& type, const std::function<void(long double)>& use) {
    static const std::vector<std::pair<std::string, std::size_t>> sizes = {
        {"unsigned_char", 1}, {"char", 1},          {"unsigned_short", 2}, {"short", 2},        {"unsigned_int", 4},
        {"int", 4},           {"unsigned_long", 8}, {"long", 8},           {"float", 4},        {"double", 8},
        {"vtkidtype", 4},     {"vtktypeint64", 8},  {"vtktypeuint64", 8},  {"vtktypeint32", 4}, {"vtktypeuint32", 4}};
    const auto found = std::find_if(sizes.begin(), sizes.end(), [&](const auto& s) { return s.first == type; });
    const bool integer = type != "float" && type != "double";
    if (found == sizes.end() || (use && !integer)) fail("unsupported data type '" + type + "'");
    if (!binary_) {
      for (long double k = 0; k < count; ++k) {
        const std::string w = word();
        char* end = nullptr;
        const long double value = std::strtold(w.c_str(), &end);
        // vtkPolyDataReader 9.1 goes on after a value that is not a number ("3\0" included) and
        // dereferences null; an integer type's value must be all digits, since VTK reads "6." as 6
        // and then fails on the "." left over in the same way.
        const std::size_t sign = !w.empty() && (w[0] == '+' || w[0] == '-') ? 1 : 0;
        const bool integer_literal = w.size() > sign && w.find_first_not_of("0123456789", sign) == std::string::npos;
        if (w.empty() || end != w.c_str() + w.size() || (integer && !integer_literal) ||
            (use && value != std::floor(value)))
          fail("bad value '" + w.substr(0, 20) + "'");
        if (use) use(value);
      }
      return;
    }
    const std::size_t line_end = text_.find('\n', at_);
    at_ = line_end == std::string::npos ? text_.size() : line_end + 1;
    const std::size_t bytes = found->second;
    if (count * bytes > static_cast<long double>(text_.size() - at_)) fail("truncated binary section");
    const bool is_signed = type.find("unsigned") == std::string::npos && type.find("uint") == std::string::npos;
    for (std::size_t k = 0; use && k < static_cast<std::size_t>(count); ++k) {
      std::uint64_t v = 0;
      for (std::size_t b = 0; b < bytes; ++b) v = (v << 8) | static_cast<unsigned char>(text_[at_ + k * bytes + b]);
      const int shift = static_cast<int>(64 - 8 * bytes);
      use(is_signed ? static_cast<long double>(static_cast<std::int64_t>(v << shift) >> shift)
                    : static_cast<long double>(v));
    }
    at_ += static_cast<std::size_t>(count) * bytes;
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw IoError(kStage, path_.string() + ": legacy VTK: " + what);
  }

 private:
  const std::filesystem::path& path_;
  std::string text_;
  bool binary_;
  std::size_t at_ = 0;
};

/// Walks the POINTS and cell sections of a legacy VTK file and checks that every cell index names
/// a point and that the section sizes agree: vtkPolyDataReader 9.1 reads a point past the end
/// (SEGV) for an out-of-range index of a strip or polygon.
void check_legacy_vtk_cells(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string version, title, format;
  std::getline(in, version);
  std::getline(in, title);
  std::getline(in, format);
  // vtkDataReader switches to the VTK 5 cell layout (OFFSETS, CONNECTIVITY) on the version's major
  // number: it must be a plain "M.m" for us to know which layout it reads.
  int major = 0, minor = 0;
  char end = '\0';
  if (std::sscanf(version.c_str(), "# vtk DataFile Version %d.%d%c", &major, &minor, &end) < 2 ||
      (end != '\0' && end != '\r' && end != ' ') || major < 0 || minor < 0)
    throw IoError(kStage, path.string() + ": legacy VTK version line '" + version.substr(0, 40) + "' is malformed");
  std::transform(format.begin(), format.end(), format.begin(), [](unsigned char c) { return std::toupper(c); });
  std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  LegacyVtkScanner scan(path, std::move(rest), format.rfind("BINARY", 0) == 0);
  long double points = 0, max_index = -1;
  std::vector<std::string> seen_sections;
  auto count = [&](const std::string& w) {
    char* end = nullptr;
    const long double value = std::strtold(w.c_str(), &end);
    if (w.empty() || end != w.c_str() + w.size() || !(value >= 0) || value != std::floor(value))
      scan.fail("bad count '" + w.substr(0, 20) + "'");
    return value;
  };
  auto index = [&](long double i) {
    if (i < 0) scan.fail("negative point index");
    max_index = std::max(max_index, i);
  };
  for (std::string key = scan.word(); !key.empty(); key = scan.word()) {
    const bool cells = key.rfind("vertices", 0) == 0 || key.rfind("lines", 0) == 0 || key.rfind("polygons", 0) == 0 ||
                       key.rfind("triangle_strips", 0) == 0;
    // vtkPolyDataReader 9.1 dereferences null on some repeated sections: each may come once.
    const std::string section =
        key.substr(0, std::min(key.find_first_not_of("abcdefghijklmnopqrstuvwxyz_"), key.size()));
    if (std::find(seen_sections.begin(), seen_sections.end(), section) != seen_sections.end())
      scan.fail("section '" + section.substr(0, 20) + "' appears twice");
    seen_sections.push_back(section);
    if (key.rfind("field", 0) == 0) scan.fail("dataset-level FIELD data is not read; remove it or convert to .vtp");
    if (key.rfind("dataset", 0) == 0) {
      scan.word();
    } else if (key.rfind("points", 0) == 0) {
      points = count(scan.word());
      scan.values(3 * points, scan.word(), nullptr);
    } else if (key.rfind("metadata", 0) == 0) {
      scan.skip_metadata();
    } else if (cells && major >= 5) {
      // "KEY offsets connectivity", then OFFSETS type values, CONNECTIVITY type values.
      const long double n_offsets = count(scan.word()), n_connectivity = count(scan.word());
      if (scan.word().rfind("offsets", 0) != 0) scan.fail(key + " without OFFSETS");
      long double previous = -1, last = 0;
      scan.values(n_offsets, scan.word(), [&](long double v) {
        if (v < previous || (previous < 0 && v != 0)) scan.fail(key + " offsets do not start at 0 and increase");
        previous = last = v;
      });
      if (last != n_connectivity)
        scan.fail(key + " offsets end at " + std::to_string(static_cast<double>(last)) +
                  ", not at the connectivity size");
      if (scan.word().rfind("connectivity", 0) != 0) scan.fail(key + " without CONNECTIVITY");
      scan.values(n_connectivity, scan.word(), index);
    } else if (cells) {
      // "KEY cells size", then per cell: its point count and the indices, `size` ints in all.
      const long double n_cells = count(scan.word()), n_values = count(scan.word());
      long double left = 0, seen = 0;  // indices left in the current cell, cells started
      scan.values(n_values, "int", [&](long double v) {
        if (left-- > 0) return index(v);
        if (v < 0) scan.fail(key + " has a negative cell size");
        left = v;
        ++seen;
      });
      if (left > 0 || seen != n_cells) scan.fail(key + " cell sizes disagree with the section size");
    } else {
      break;  // attributes (POINT_DATA, CELL_DATA) or a keyword VTK reports itself: no more cells
    }
  }
  if (max_index >= points)
    scan.fail("a cell refers to point " + std::to_string(static_cast<double>(max_index)) + " but the file has " +
              std::to_string(static_cast<double>(points)) + " points");
}

/// Every count a legacy VTK file announces must fit in the file before vtkPolyDataReader
/// allocates for it (each value takes at least one byte).
void check_legacy_vtk(const std::filesystem::path& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  long double tuples = 0;
  bool attributes = false;  // inside POINT_DATA / CELL_DATA
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.size() > 200 || number <= 2) continue;  // data or the title, not a keyword line
    std::string key = line.substr(0, line.find_first_of(" \t\r"));
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
    attributes = attributes || key.rfind("point_data", 0) == 0 || key.rfind("cell_data", 0) == 0;
    // vtkPolyDataReader 9.1 dereferences a null field when a dataset-level FIELD block is malformed.
    if (!attributes && key.rfind("field", 0) == 0)
      throw IoError(kStage, path.string() + ": legacy VTK dataset-level FIELD data (line " + std::to_string(number) +
                                ") is not read; remove it or convert the file to .vtp");
    const long double values = legacy_vtk_values(line, tuples);
    if (values < 0)
      throw IoError(kStage, path.string() + ": malformed legacy VTK line " + std::to_string(number) + " '" +
                                line.substr(0, 60) + "' (expected a count and a type, or two counts)");
    if (values > static_cast<long double>(size))
      throw IoError(kStage, path.string() + ": legacy VTK line '" + line.substr(0, 60) +
                                "' announces more values than a file of " + std::to_string(size) + " bytes holds");
  }
  check_legacy_vtk_cells(path);
}

}  // namespace tubemesh::detail
