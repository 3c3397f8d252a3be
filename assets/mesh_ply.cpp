// PLY reader (ASCII, binary little- and big-endian): vertex positions, normals, colours, texture coordinates and
// polygon faces; other elements and properties are skipped. Written here because assimp 5.2's binary PLY parser
// eats data bytes that look like white space right after end_header and then crashes on the misaligned data.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "assets/mesh_readers.h"

namespace twinlabel::internal {
namespace {

enum class Format { kAscii, kLittle, kBig };
enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64, kInvalid };

constexpr uint64_t kMaxListLength = 1024;

Type ParseType(const std::string& t) {
  if (t == "char" || t == "int8") return Type::kInt8;
  if (t == "uchar" || t == "uint8") return Type::kUint8;
  if (t == "short" || t == "int16") return Type::kInt16;
  if (t == "ushort" || t == "uint16") return Type::kUint16;
  if (t == "int" || t == "int32") return Type::kInt32;
  if (t == "uint" || t == "uint32") return Type::kUint32;
  if (t == "float" || t == "float32") return Type::kFloat32;
  if (t == "double" || t == "float64") return Type::kFloat64;
  return Type::kInvalid;
}

size_t TypeSize(Type t) {
  switch (t) {
    case Type::kInt8: case Type::kUint8: return 1;
    case Type::kInt16: case Type::kUint16: return 2;
    case Type::kInt32: case Type::kUint32: case Type::kFloat32: return 4;
    case Type::kFloat64: return 8;
    case Type::kInvalid: break;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::kInvalid;
  bool is_list = false;
  Type count_type = Type::kInvalid;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

class PlyParser {
 public:
  PlyParser(std::string data, std::string file) : data_(std::move(data)), file_(std::move(file)) {}
  StatusOr<MeshPart> Parse(bool allow_points);

 private:
  Status Error(const std::string& message) const { return Status::Error(message).WithContext(file_); }
  Status ParseHeader();
  Status ReadValue(Type type, double* value);
  Status ReadElement(const Element& element);

  std::string data_;
  std::string file_;
  size_t pos_ = 0;
  Format format_ = Format::kAscii;
  std::vector<Element> elements_;
  TriangleMesh mesh_;
  bool have_vertices_ = false;
  uint64_t color_components_ = 0;
  bool float_colors_ = false;
};

Status PlyParser::ParseHeader() {
  const size_t end = data_.find("end_header");
  if (data_.compare(0, 3, "ply") != 0 || end == std::string::npos)
    return Error("not a PLY file (it must start with 'ply' and have an 'end_header' line)");
  size_t body = data_.find('\n', end);
  if (body == std::string::npos) return Error("the file ends after end_header");
  pos_ = body + 1;  // exactly one line break: binary data may start with a byte that looks like white space
  std::istringstream lines(data_.substr(0, end));
  std::string line;
  bool have_format = false;
  while (std::getline(lines, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    if (!(words >> keyword) || keyword == "ply" || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      std::string f;
      words >> f;
      if (f == "ascii") format_ = Format::kAscii;
      else if (f == "binary_little_endian") format_ = Format::kLittle;
      else if (f == "binary_big_endian") format_ = Format::kBig;
      else return Error("unknown PLY format '" + f + "'");
      have_format = true;
    } else if (keyword == "element") {
      Element e;
      std::string count;
      if (!(words >> e.name >> count)) return Error("bad element line '" + line + "'");
      char* stop = nullptr;
      e.count = std::strtoull(count.c_str(), &stop, 10);
      if (*stop != '\0' || count[0] == '-') return Error("bad element count '" + count + "'");
      if (e.count > kMaxMeshElements) return Error("element '" + e.name + "' count " + count + " is too large");
      elements_.push_back(e);
    } else if (keyword == "property") {
      if (elements_.empty()) return Error("a property comes before any element");
      Property p;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> p.name;
        p.is_list = true;
        p.count_type = ParseType(count_type);
        p.type = ParseType(item_type);
        if (p.count_type == Type::kInvalid || p.count_type == Type::kFloat32 || p.count_type == Type::kFloat64)
          return Error("bad list count type '" + count_type + "'");
      } else {
        p.type = ParseType(type);
        words >> p.name;
      }
      if (p.type == Type::kInvalid) return Error("unknown property type in '" + line + "'");
      if (elements_.back().properties.size() >= 256) return Error("too many properties in one element");
      elements_.back().properties.push_back(p);
    } else {
      return Error("unexpected header line '" + line.substr(0, 60) + "'");
    }
  }
  if (!have_format) return Error("the header has no format line");
  // Reject counts that cannot fit in the rest of the file before allocating anything.
  uint64_t min_bytes = 0;
  for (const Element& e : elements_) {
    uint64_t per = 0;
    for (const Property& p : e.properties) per += format_ == Format::kAscii ? 2 : TypeSize(p.is_list ? p.count_type : p.type);
    if (per > 0 && e.count > (data_.size() - pos_) / per + 1)
      return Error("element '" + e.name + "' declares " + std::to_string(e.count) +
                   " entries but the file is too short for them (truncated?)");
    min_bytes += e.count * per;
  }
  if (min_bytes > data_.size() - pos_ + 1) return Error("the file is too short for its header (truncated?)");
  return Status::Ok();
}

Status PlyParser::ReadValue(Type type, double* value) {
  if (format_ == Format::kAscii) {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    size_t end = pos_;
    while (end < data_.size() && !std::isspace(static_cast<unsigned char>(data_[end]))) ++end;
    if (end == pos_) return Error("the file ends early (truncated?)");
    const std::string token(data_, pos_, end - pos_);
    char* stop = nullptr;
    *value = std::strtod(token.c_str(), &stop);
    if (*stop != '\0') return Error(std::string("'").append(token, 0, 30).append("' is not a number"));
    pos_ = end;
    return Status::Ok();
  }
  const size_t size = TypeSize(type);
  if (size > data_.size() - pos_) return Error("the file ends early (truncated?)");
  unsigned char bytes[8];
  std::memcpy(bytes, data_.data() + pos_, size);
  pos_ += size;
  if (format_ == Format::kBig) std::reverse(bytes, bytes + size);  // to the little-endian host order
  switch (type) {
    case Type::kInt8: { int8_t v; std::memcpy(&v, bytes, 1); *value = v; break; }
    case Type::kUint8: *value = bytes[0]; break;
    case Type::kInt16: { int16_t v; std::memcpy(&v, bytes, 2); *value = v; break; }
    case Type::kUint16: { uint16_t v; std::memcpy(&v, bytes, 2); *value = v; break; }
    case Type::kInt32: { int32_t v; std::memcpy(&v, bytes, 4); *value = v; break; }
    case Type::kUint32: { uint32_t v; std::memcpy(&v, bytes, 4); *value = v; break; }
    case Type::kFloat32: { float v; std::memcpy(&v, bytes, 4); *value = v; break; }
    case Type::kFloat64: std::memcpy(value, bytes, 8); break;
    case Type::kInvalid: return Error("invalid property type");
  }
  return Status::Ok();
}

Status PlyParser::ReadElement(const Element& e) {
  const bool is_vertex = e.name == "vertex" && !have_vertices_;
  const bool is_face = e.name == "face";
  // Column of each vertex attribute among the element's properties, -1 when absent.
  auto find = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      for (size_t i = 0; i < e.properties.size(); ++i)
        if (!e.properties[i].is_list && e.properties[i].name == n) return static_cast<int>(i);
    return -1;
  };
  const int xyz[3] = {find({"x"}), find({"y"}), find({"z"})};
  const int nrm[3] = {find({"nx"}), find({"ny"}), find({"nz"})};
  const int rgb[3] = {find({"red", "r", "diffuse_red"}), find({"green", "g", "diffuse_green"}),
                      find({"blue", "b", "diffuse_blue"})};
  const int uv[2] = {find({"u", "s", "texture_u", "texture_s"}), find({"v", "t", "texture_v", "texture_t"})};
  int face_list = -1;
  for (size_t i = 0; i < e.properties.size(); ++i)
    if (e.properties[i].is_list && (e.properties[i].name == "vertex_indices" || e.properties[i].name == "vertex_index"))
      face_list = static_cast<int>(i);
  if (is_vertex) {
    if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) return Error("the vertex element has no x, y, z properties");
    have_vertices_ = true;
    mesh_.positions.resize(e.count);
    if (nrm[0] >= 0 && nrm[1] >= 0 && nrm[2] >= 0) mesh_.normals.resize(e.count);
    if (rgb[0] >= 0 && rgb[1] >= 0 && rgb[2] >= 0) {
      mesh_.colors.resize(e.count);
      float_colors_ = e.properties[rgb[0]].type == Type::kFloat32 || e.properties[rgb[0]].type == Type::kFloat64;
    }
    if (uv[0] >= 0 && uv[1] >= 0) mesh_.uvs.resize(e.count);
  }
  std::vector<double> row(e.properties.size());
  std::vector<double> list;
  for (uint64_t k = 0; k < e.count; ++k) {
    for (size_t i = 0; i < e.properties.size(); ++i) {
      const Property& p = e.properties[i];
      if (!p.is_list) {
        if (Status s = ReadValue(p.type, &row[i]); !s.ok()) return s;
        continue;
      }
      double n = 0;
      if (Status s = ReadValue(p.count_type, &n); !s.ok()) return s;
      if (!(n >= 0 && n <= kMaxListLength) || n != std::floor(n))
        return Error(e.name + " " + std::to_string(k) + ": list '" + p.name + "' has an invalid length " +
                     std::to_string(n) + " (the data does not match the header?)");
      list.resize(static_cast<size_t>(n));
      for (double& v : list)
        if (Status s = ReadValue(p.type, &v); !s.ok()) return s;
      if (is_face && static_cast<int>(i) == face_list && list.size() >= 3) {
        for (double v : list)
          if (v < 0 || v >= static_cast<double>(mesh_.positions.size()) || v != std::floor(v))
            return Error("face " + std::to_string(k) + " refers to vertex " + std::to_string(static_cast<int64_t>(v)) +
                         " but there are " + std::to_string(mesh_.positions.size()) + " vertices");
        for (size_t j = 1; j + 1 < list.size(); ++j)
          mesh_.faces.push_back({static_cast<uint32_t>(list[0]), static_cast<uint32_t>(list[j]),
                                 static_cast<uint32_t>(list[j + 1])});
      }
    }
    if (!is_vertex) continue;
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(row[xyz[c]])) return Error("vertex " + std::to_string(k) + " has a non-finite coordinate");
      mesh_.positions[k][c] = static_cast<float>(row[xyz[c]]);
      if (!mesh_.normals.empty()) mesh_.normals[k][c] = std::isfinite(row[nrm[c]]) ? static_cast<float>(row[nrm[c]]) : 0.f;
      if (!mesh_.colors.empty()) {
        const double v = float_colors_ ? row[rgb[c]] : row[rgb[c]] / 255.0;
        mesh_.colors[k][c] = static_cast<float>(std::isfinite(v) ? std::clamp(v, 0.0, 1.0) : 0.0);
      }
    }
    if (!mesh_.uvs.empty()) mesh_.uvs[k] = Eigen::Vector2f(static_cast<float>(row[uv[0]]), static_cast<float>(row[uv[1]]));
  }
  return Status::Ok();
}

StatusOr<MeshPart> PlyParser::Parse(bool allow_points) {
  if (Status s = ParseHeader(); !s.ok()) return s;
  bool vertex_seen = false;
  for (const Element& e : elements_) {
    if (e.name == "vertex") vertex_seen = true;
    if (e.name == "face" && !vertex_seen) return Error("the face element comes before the vertex element");
    if (Status s = ReadElement(e); !s.ok()) return s;
  }
  if (!have_vertices_ || mesh_.positions.empty()) return Error("the file has no vertices");
  if (mesh_.faces.empty() && !allow_points)
    return Error("the file has no faces (" + std::to_string(mesh_.positions.size()) +
                 " vertices only; a point cloud? load it as one)");
  MeshPart part;
  part.mesh = std::move(mesh_);
  return part;
}

}  // namespace

StatusOr<std::vector<MeshPart>> ReadPlyParts(const std::string& path, bool allow_points) {
  return ParseWholeFile<PlyParser>(path, allow_points);
}

}  // namespace twinlabel::internal
