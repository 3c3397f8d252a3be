// VTK legacy POLYDATA reader (ASCII and big-endian BINARY; old "n size" and 5.1 OFFSETS/CONNECTIVITY cell layouts).
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "assets/mesh_readers.h"

namespace twinlabel::internal {
namespace {

enum class CellKind { kVertices, kLines, kPolygons, kStrips };

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> SplitWords(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  std::string w;
  while (in >> w) words.push_back(w);
  return words;
}

// Bytes per value of a legacy data type name, 0 when unknown or not byte-sized ("bit").
size_t TypeSize(const std::string& type_name) {
  const std::string t = Lower(type_name);
  if (t == "float" || t == "int" || t == "unsigned_int" || t == "vtktypeint32" || t == "vtktypeuint32" ||
      t == "vtkidtype")
    return 4;
  if (t == "double" || t == "long" || t == "unsigned_long" || t == "vtktypeint64" || t == "vtktypeuint64")
    return 8;
  if (t == "short" || t == "unsigned_short") return 2;
  if (t == "char" || t == "unsigned_char" || t == "signed_char") return 1;
  return 0;
}

bool IsFloatType(const std::string& type_name) {
  const std::string t = Lower(type_name);
  return t == "float" || t == "double";
}

bool IsSignedType(const std::string& type_name) {
  const std::string t = Lower(type_name);
  return t.rfind("unsigned", 0) != 0 && t != "vtktypeuint32" && t != "vtktypeuint64";
}

class VtkParser {
 public:
  VtkParser(std::string data, std::string file) : data_(std::move(data)), file_(std::move(file)) {}

  StatusOr<MeshPart> Parse(bool allow_points);

 private:
  Status Error(const std::string& message) const { return Status::Error(message).WithContext(file_); }

  // Reads the next line exactly as it is (header lines, METADATA blocks); false at the end of the data.
  bool RawLine(std::string* line) {
    if (pos_ >= data_.size()) return false;
    size_t end = data_.find('\n', pos_);
    if (end == std::string::npos) end = data_.size();
    line->assign(data_, pos_, end - pos_);
    while (!line->empty() && (line->back() == '\r' || line->back() == ' ' || line->back() == '\t'))
      line->pop_back();
    pos_ = std::min(end + 1, data_.size());
    return true;
  }

  // Skips blank space, then reads one keyword line.
  bool KeywordLine(std::string* line) {
    SkipSpace();
    return RawLine(line);
  }

  void SkipSpace() {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
  }

  size_t Remaining() const { return data_.size() - pos_; }

  // Checks that `count` values of `type` can be present in the rest of the file before anything is allocated.
  Status CheckCount(uint64_t count, const std::string& type, const std::string& what) const {
    if (count > kMaxMeshElements) return Error(what + ": count " + std::to_string(count) + " is too large");
    const size_t size = TypeSize(type);
    if (size == 0) return Error(what + ": unsupported data type '" + type + "'");
    const uint64_t min_bytes = binary_ ? count * size : count * 2 - (count > 0 ? 1 : 0);
    if (min_bytes > Remaining())
      return Error(what + ": the file ends before its " + std::to_string(count) + " values (truncated?)");
    return Status::Ok();
  }

  // Reads `count` numbers of `type` (ASCII text or big-endian binary) as doubles.
  Status ReadValues(uint64_t count, const std::string& type, const std::string& what, std::vector<double>* out) {
    if (Status s = CheckCount(count, type, what); !s.ok()) return s;
    out->resize(count);
    if (binary_) {
      const size_t size = TypeSize(type);
      const bool is_float = IsFloatType(type);
      const bool is_signed = IsSignedType(type);
      const auto* bytes = reinterpret_cast<const unsigned char*>(data_.data() + pos_);
      for (uint64_t i = 0; i < count; ++i, bytes += size) {
        uint64_t bits = 0;
        for (size_t b = 0; b < size; ++b) bits = (bits << 8) | bytes[b];
        double value = 0.0;
        if (is_float && size == 4) {
          const uint32_t u = static_cast<uint32_t>(bits);
          float f;
          std::memcpy(&f, &u, 4);
          value = f;
        } else if (is_float) {
          std::memcpy(&value, &bits, 8);
        } else if (is_signed && size < 8) {
          const uint64_t sign = uint64_t{1} << (8 * size - 1);
          value = static_cast<double>(static_cast<int64_t>((bits ^ sign) - sign));
        } else if (is_signed) {
          value = static_cast<double>(static_cast<int64_t>(bits));
        } else {
          value = static_cast<double>(bits);
        }
        (*out)[i] = value;
      }
      pos_ += count * size;
      return Status::Ok();
    }
    for (uint64_t i = 0; i < count; ++i) {
      SkipSpace();
      size_t end = pos_;
      while (end < data_.size() && !std::isspace(static_cast<unsigned char>(data_[end]))) ++end;
      if (end == pos_) return Error(what + ": the file ends after " + std::to_string(i) + " of " +
                                    std::to_string(count) + " values");
      const std::string token(data_, pos_, end - pos_);
      char* parse_end = nullptr;
      const double value = std::strtod(token.c_str(), &parse_end);
      if (parse_end == token.c_str() || *parse_end != '\0')
        return Error(what + ": '" + token + "' is not a number");
      (*out)[i] = value;
      pos_ = end;
    }
    return Status::Ok();
  }

  Status ReadCells(CellKind kind, uint64_t a, uint64_t b, const std::string& keyword);
  Status ReadAttribute(const std::vector<std::string>& words, bool point_context, uint64_t context_count);
  void SkipMetadata() {
    std::string line;
    while (RawLine(&line)) {
      if (line.empty()) break;
    }
  }

  std::string data_;
  std::string file_;
  size_t pos_ = 0;
  bool binary_ = false;
  std::vector<Eigen::Vector3f> points_;
  bool have_points_ = false;
  std::vector<std::array<uint32_t, 3>> faces_;
  std::vector<Eigen::Vector3f> normals_;
  std::vector<Eigen::Vector3f> colors_;
  std::vector<Eigen::Vector2f> uvs_;
  uint64_t num_cells_ = 0;
  uint64_t skipped_cells_ = 0;
};

Status VtkParser::ReadCells(CellKind kind, uint64_t a, uint64_t b, const std::string& keyword) {
  if (!have_points_) return Error(keyword + " comes before POINTS");
  // The 5.1 layout: "<KIND> n_offsets n_connectivity" then OFFSETS and CONNECTIVITY arrays.
  size_t peek = pos_;
  if (!binary_)
    while (peek < data_.size() && std::isspace(static_cast<unsigned char>(data_[peek]))) ++peek;
  const bool new_layout = data_.compare(peek, 7, "OFFSETS") == 0;
  std::vector<std::pair<uint64_t, uint64_t>> ranges;  // [begin, end) into conn per cell
  std::vector<double> conn;
  if (new_layout) {
    std::string line;
    KeywordLine(&line);
    std::vector<std::string> w = SplitWords(line);
    if (w.size() < 2) return Error(keyword + ": OFFSETS line has no data type");
    std::vector<double> offsets;
    if (Status s = ReadValues(a, w[1], keyword + " OFFSETS", &offsets); !s.ok()) return s;
    if (!KeywordLine(&line)) return Error(keyword + ": CONNECTIVITY missing after OFFSETS");
    w = SplitWords(line);
    if (w.size() < 2 || Upper(w[0]) != "CONNECTIVITY") return Error(keyword + ": expected CONNECTIVITY, got '" +
                                                                    line.substr(0, 40) + "'");
    if (Status s = ReadValues(b, w[1], keyword + " CONNECTIVITY", &conn); !s.ok()) return s;
    if (a == 0) return Status::Ok();
    if (offsets[0] != 0 || offsets[a - 1] != static_cast<double>(b))
      return Error(keyword + ": OFFSETS must start at 0 and end at the connectivity size " + std::to_string(b));
    for (uint64_t i = 0; i + 1 < a; ++i) {
      if (offsets[i + 1] < offsets[i]) return Error(keyword + ": OFFSETS decrease at cell " + std::to_string(i));
      ranges.emplace_back(static_cast<uint64_t>(offsets[i]), static_cast<uint64_t>(offsets[i + 1]));
    }
  } else {
    if (a > b) return Error(keyword + ": " + std::to_string(a) + " cells cannot fit in " + std::to_string(b) +
                            " values");
    if (Status s = ReadValues(b, "int", keyword, &conn); !s.ok()) return s;
    uint64_t i = 0;
    for (uint64_t cell = 0; cell < a; ++cell) {
      if (i >= b) return Error(keyword + ": cell " + std::to_string(cell) + " lies beyond the declared size");
      const double n = conn[i];
      if (n < 0 || n > static_cast<double>(b - i - 1))
        return Error(keyword + ": cell " + std::to_string(cell) + " has an invalid point count " +
                     std::to_string(static_cast<int64_t>(n)));
      ranges.emplace_back(i + 1, i + 1 + static_cast<uint64_t>(n));
      i += 1 + static_cast<uint64_t>(n);
    }
  }
  const double num_points = static_cast<double>(points_.size());
  for (const auto& range : ranges) {
    const uint64_t begin = range.first, end = range.second;  // plain locals: clang 14 cannot capture bindings
    for (uint64_t k = begin; k < end; ++k) {
      if (conn[k] < 0 || conn[k] >= num_points || conn[k] != std::floor(conn[k]))
        return Error(keyword + ": cell " + std::to_string(num_cells_) + " refers to point " +
                     std::to_string(static_cast<int64_t>(conn[k])) + " but there are " +
                     std::to_string(points_.size()) + " points");
    }
    ++num_cells_;
    const uint64_t n = end - begin;
    auto at = [&](uint64_t k) { return static_cast<uint32_t>(conn[begin + k]); };
    if (kind == CellKind::kPolygons) {
      if (n < 3) { ++skipped_cells_; continue; }
      for (uint64_t k = 1; k + 1 < n; ++k) faces_.push_back({at(0), at(k), at(k + 1)});
    } else if (kind == CellKind::kStrips) {
      if (n < 3) { ++skipped_cells_; continue; }
      for (uint64_t k = 0; k + 2 < n; ++k) {
        if (k % 2 == 0) faces_.push_back({at(k), at(k + 1), at(k + 2)});
        else faces_.push_back({at(k + 1), at(k), at(k + 2)});
      }
    }
  }
  return Status::Ok();
}

Status VtkParser::ReadAttribute(const std::vector<std::string>& words, bool point_context, uint64_t count) {
  const std::string kw = Upper(words[0]);
  const bool for_points = point_context && count == points_.size();
  std::vector<double> values;
  if (kw == "NORMALS" || kw == "VECTORS") {
    if (words.size() < 3) return Error(kw + " needs a name and a data type");
    if (count > kMaxMeshElements) return Error(kw + ": count too large");
    if (Status s = ReadValues(3 * count, words[2], kw, &values); !s.ok()) return s;
    if (kw == "NORMALS" && for_points) {
      normals_.resize(count);
      for (uint64_t i = 0; i < count; ++i)
        normals_[i] = Eigen::Vector3f(static_cast<float>(values[3 * i]), static_cast<float>(values[3 * i + 1]),
                                      static_cast<float>(values[3 * i + 2]));
    }
  } else if (kw == "SCALARS") {
    if (words.size() < 3) return Error("SCALARS needs a name and a data type");
    const uint64_t components = words.size() >= 4 ? std::strtoull(words[3].c_str(), nullptr, 10) : 1;
    if (components < 1 || components > 4) return Error("SCALARS: invalid component count " + words[3]);
    const size_t mark = pos_;
    std::string line;
    if (KeywordLine(&line) && Upper(line).rfind("LOOKUP_TABLE", 0) != 0) pos_ = mark;  // optional in practice
    if (count > kMaxMeshElements) return Error("SCALARS: count too large");
    if (Status s = ReadValues(components * count, words[2], "SCALARS", &values); !s.ok()) return s;
  } else if (kw == "COLOR_SCALARS") {
    if (words.size() < 3) return Error("COLOR_SCALARS needs a name and a component count");
    const uint64_t components = std::strtoull(words[2].c_str(), nullptr, 10);
    if (components < 1 || components > 4) return Error("COLOR_SCALARS: invalid component count " + words[2]);
    if (count > kMaxMeshElements) return Error("COLOR_SCALARS: count too large");
    if (Status s = ReadValues(components * count, binary_ ? "unsigned_char" : "float", "COLOR_SCALARS", &values);
        !s.ok())
      return s;
    if (for_points && components >= 3) {
      const double scale = binary_ ? 1.0 / 255.0 : 1.0;
      colors_.resize(count);
      for (uint64_t i = 0; i < count; ++i)
        for (int c = 0; c < 3; ++c)
          colors_[i][c] = static_cast<float>(std::clamp(values[components * i + c] * scale, 0.0, 1.0));
    }
  } else if (kw == "LOOKUP_TABLE") {
    if (words.size() < 3) return Error("LOOKUP_TABLE needs a name and a size");
    const uint64_t size = std::strtoull(words[2].c_str(), nullptr, 10);
    if (size > kMaxMeshElements) return Error("LOOKUP_TABLE: size too large");
    if (Status s = ReadValues(4 * size, binary_ ? "unsigned_char" : "float", "LOOKUP_TABLE", &values); !s.ok())
      return s;
  } else if (kw == "TEXTURE_COORDINATES") {
    if (words.size() < 4) return Error("TEXTURE_COORDINATES needs a name, a dimension and a data type");
    const uint64_t dim = std::strtoull(words[2].c_str(), nullptr, 10);
    if (dim < 1 || dim > 3) return Error("TEXTURE_COORDINATES: invalid dimension " + words[2]);
    if (count > kMaxMeshElements) return Error("TEXTURE_COORDINATES: count too large");
    if (Status s = ReadValues(dim * count, words[3], "TEXTURE_COORDINATES", &values); !s.ok()) return s;
    if (for_points && dim >= 2) {
      uvs_.resize(count);
      for (uint64_t i = 0; i < count; ++i)
        uvs_[i] = Eigen::Vector2f(static_cast<float>(values[dim * i]), static_cast<float>(values[dim * i + 1]));
    }
  } else if (kw == "TENSORS") {
    if (words.size() < 3) return Error("TENSORS needs a name and a data type");
    if (count > kMaxMeshElements) return Error("TENSORS: count too large");
    if (Status s = ReadValues(9 * count, words[2], "TENSORS", &values); !s.ok()) return s;
  } else if (kw == "FIELD") {
    if (words.size() < 3) return Error("FIELD needs a name and an array count");
    const uint64_t arrays = std::strtoull(words[2].c_str(), nullptr, 10);
    if (arrays > 1024) return Error("FIELD: too many arrays (" + words[2] + ")");
    for (uint64_t k = 0; k < arrays; ++k) {
      std::string line;
      if (!KeywordLine(&line)) return Error("FIELD: the file ends before array " + std::to_string(k));
      if (Upper(line) == "METADATA") { SkipMetadata(); --k; continue; }
      const std::vector<std::string> w = SplitWords(line);
      if (w.size() < 4) return Error("FIELD: bad array line '" + line.substr(0, 60) + "'");
      const uint64_t comps = std::strtoull(w[1].c_str(), nullptr, 10);
      const uint64_t tuples = std::strtoull(w[2].c_str(), nullptr, 10);
      if (comps > 64 || tuples > kMaxMeshElements) return Error("FIELD: array '" + w[0] + "' is too large");
      if (Status s = ReadValues(comps * tuples, w[3], "FIELD " + w[0], &values); !s.ok()) return s;
    }
  } else {
    return Error("unsupported section '" + words[0] + "'");
  }
  return Status::Ok();
}

StatusOr<MeshPart> VtkParser::Parse(bool allow_points) {
  std::string line;
  if (!RawLine(&line) || line.rfind("# vtk DataFile Version", 0) != 0)
    return Error("not a VTK legacy file (the first line must be '# vtk DataFile Version x.y')");
  std::string title;
  RawLine(&title);
  if (!RawLine(&line)) return Error("the file ends inside the header");
  const std::string format = Upper(SplitWords(line).empty() ? "" : SplitWords(line)[0]);
  if (format == "BINARY") binary_ = true;
  else if (format != "ASCII") return Error("third line must be ASCII or BINARY, got '" + line.substr(0, 40) + "'");
  if (!KeywordLine(&line)) return Error("no DATASET line");
  std::vector<std::string> words = SplitWords(line);
  if (words.size() < 2 || Upper(words[0]) != "DATASET") return Error("expected a DATASET line, got '" +
                                                                     line.substr(0, 40) + "'");
  if (Upper(words[1]) != "POLYDATA")
    return Error("only DATASET POLYDATA is supported (this file is " + words[1] + ")");

  bool point_context = false;
  uint64_t context_count = 0;
  while (KeywordLine(&line)) {
    words = SplitWords(line);
    if (words.empty()) continue;
    const std::string kw = Upper(words[0]);
    if (kw == "POINTS") {
      if (have_points_) return Error("more than one POINTS section");
      if (words.size() < 3) return Error("POINTS needs a count and a data type");
      const uint64_t n = std::strtoull(words[1].c_str(), nullptr, 10);
      std::vector<double> values;
      if (n > kMaxMeshElements) return Error("POINTS: count " + words[1] + " is too large");
      if (Status s = ReadValues(3 * n, words[2], "POINTS", &values); !s.ok()) return s;
      points_.resize(n);
      for (uint64_t i = 0; i < n; ++i) {
        for (int c = 0; c < 3; ++c) {
          if (!std::isfinite(values[3 * i + c]))
            return Error("point " + std::to_string(i) + " has a non-finite coordinate");
          points_[i][c] = static_cast<float>(values[3 * i + c]);
        }
      }
      have_points_ = true;
    } else if (kw == "VERTICES" || kw == "LINES" || kw == "POLYGONS" || kw == "TRIANGLE_STRIPS") {
      if (words.size() < 3) return Error(kw + " needs two counts");
      const uint64_t a = std::strtoull(words[1].c_str(), nullptr, 10);
      const uint64_t b = std::strtoull(words[2].c_str(), nullptr, 10);
      if (a > kMaxMeshElements || b > kMaxMeshElements) return Error(kw + ": counts too large");
      const CellKind kind = kw == "VERTICES" ? CellKind::kVertices
                            : kw == "LINES"  ? CellKind::kLines
                            : kw == "POLYGONS" ? CellKind::kPolygons
                                               : CellKind::kStrips;
      if (Status s = ReadCells(kind, a, b, kw); !s.ok()) return s;
    } else if (kw == "POINT_DATA" || kw == "CELL_DATA") {
      if (words.size() < 2) return Error(kw + " needs a count");
      point_context = kw == "POINT_DATA";
      context_count = std::strtoull(words[1].c_str(), nullptr, 10);
      if (context_count > kMaxMeshElements) return Error(kw + ": count too large");
    } else if (kw == "METADATA") {
      SkipMetadata();
    } else if (kw == "FIELD" && context_count == 0) {
      // Dataset-level field data (before POINTS): arrays with their own tuple counts.
      if (Status s = ReadAttribute(words, false, 0); !s.ok()) return s;
    } else if (kw == "NORMALS" || kw == "VECTORS" || kw == "SCALARS" || kw == "COLOR_SCALARS" ||
               kw == "LOOKUP_TABLE" || kw == "TEXTURE_COORDINATES" || kw == "TENSORS" || kw == "FIELD") {
      if (Status s = ReadAttribute(words, point_context, context_count); !s.ok()) {
        // Attributes are optional: keep the geometry when a trailing attribute is unreadable.
        if (!faces_.empty()) break;
        return s;
      }
    } else {
      if (!have_points_) return Error("unexpected section '" + line.substr(0, 40) + "'");
      break;  // Unknown trailing data: the geometry is complete.
    }
  }
  if (!have_points_) return Error("no POINTS section");
  if (faces_.empty() && !allow_points)
    return Error("no polygons or triangle strips (" + std::to_string(points_.size()) +
                 " points only; load it as a point cloud)");
  MeshPart part;
  part.mesh.positions = std::move(points_);
  part.mesh.faces = std::move(faces_);
  if (normals_.size() == part.mesh.positions.size()) part.mesh.normals = std::move(normals_);
  if (colors_.size() == part.mesh.positions.size()) part.mesh.colors = std::move(colors_);
  if (uvs_.size() == part.mesh.positions.size()) part.mesh.uvs = std::move(uvs_);
  return part;
}

}  // namespace

StatusOr<std::vector<MeshPart>> ReadVtkParts(const std::string& path, bool allow_points) {
  return ParseWholeFile<VtkParser>(path, allow_points);
}

}  // namespace twinlabel::internal
