// Twin descriptions guessed from meshes, with the doubtful guesses spelled out (issue 20).
#include "assets/twin_guess.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "assets/twin_internal.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

std::string Mm(double v) {
  std::ostringstream out;
  out.precision(v >= 100 ? 0 : 1);
  out << std::fixed << v;
  return out.str();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Eigen::Vector3d MedianPoint(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d m;
  for (int k = 0; k < 3; ++k) {
    std::vector<double> c;
    for (const Eigen::Vector3d& p : points) c.push_back(p[k]);
    m[k] = Median(c);
  }
  return m;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Distance of each structure's centroid from the others (leave-one-out median centroid) and the others' spread.
struct FarCheck {
  double distance = 0.0;
  double spread = 0.0;
  bool far = false;
};

std::vector<FarCheck> CheckFar(const std::vector<Eigen::Vector3d>& centroids, double scale,
                               const TwinGuessOptions& options) {
  std::vector<FarCheck> out(centroids.size());
  if (centroids.size() < 3) return out;
  for (size_t i = 0; i < centroids.size(); ++i) {
    std::vector<Eigen::Vector3d> others;
    for (size_t j = 0; j < centroids.size(); ++j)
      if (j != i) others.push_back(centroids[j]);
    const Eigen::Vector3d centre = MedianPoint(others);
    std::vector<double> d;
    for (const Eigen::Vector3d& p : others) d.push_back((p - centre).norm() * scale);
    out[i].spread = Median(d);
    out[i].distance = (centroids[i] - centre).norm() * scale;
    out[i].far = out[i].distance > options.far_min_mm && out[i].distance > options.far_factor * out[i].spread;
  }
  return out;
}

}  // namespace

std::vector<std::string> ReviewTwinGuesses(PatientTwin* twin, bool fix, std::string* units,
                                           const TwinGuessOptions& options) {
  std::vector<std::string> warnings;
  std::vector<TwinStructure>& structures = twin->structures;
  double scale = 1.0;
  *units = "mm";
  // Units: per mesh, and for the twin as a whole (then the description says "m").
  const BoundingBox all = twin->Bounds();
  const double twin_diagonal = all.Empty() ? 0.0 : (all.max - all.min).norm();
  if (twin_diagonal > 0 && twin_diagonal < options.metres_diagonal) {
    *units = "m";
    scale = 1000.0;
    warnings.push_back("units: the whole twin is " + std::to_string(twin_diagonal) +
                             " across (bounding-box diagonal); that looks like metres, so the description says "
                             "\"units\": \"m\" (change it to \"mm\" if the organ really is that small)");
  } else {
    for (const TwinStructure& s : structures) {
      const BoundingBox b = s.mesh.Bounds();
      const double d = b.Empty() ? 0.0 : (b.max - b.min).norm();
      if (d > 0 && d < options.metres_diagonal)
        warnings.push_back("units: '" + s.name + "' (" + fs::path(s.file).filename().string() + ") is " +
                                 std::to_string(d) + " across (bounding-box diagonal) while the twin is " +
                                 Mm(twin_diagonal) +
                                 " mm: it looks like metres; scale that mesh by 1000 (one twin has one unit)");
    }
  }

  // Far meshes: centroid distance from the others against the others' spread.
  std::vector<Eigen::Vector3d> centroids;
  for (const TwinStructure& s : structures) centroids.push_back(s.mesh.Centroid());
  const std::vector<FarCheck> far = CheckFar(centroids, scale, options);
  for (size_t i = 0; i < structures.size(); ++i)
    if (far[i].far)
      warnings.push_back("far mesh: '" + structures[i].name + "' (" +
                               fs::path(structures[i].file).filename().string() + ") has its centroid " +
                               Mm(far[i].distance) + " mm from the other structures' (their median distance from their centre is " +
                               Mm(far[i].spread) + " mm): is it in another frame, or another patient?");

  // The parenchyma anchors the pose and the canonical frame: two claimants are a doubtful guess.
  std::vector<size_t> parenchyma;
  for (size_t i = 0; i < structures.size(); ++i)
    if (structures[i].role == StructureRole::kParenchyma) parenchyma.push_back(i);
  if (parenchyma.size() > 1) {
    std::string names;
    for (size_t i : parenchyma)
      names += (names.empty() ? "" : ", ") + std::string("'") + structures[i].name + "' (" +
               fs::path(structures[i].file).filename().string() + ")";
    std::string w = "duplicate role: " + std::to_string(parenchyma.size()) + " meshes claim the parenchyma: " + names;
    size_t kept = 0;
    for (size_t i : parenchyma) kept += far[i].far ? 0 : 1;
    if (kept >= 1 && kept < parenchyma.size()) {
      std::string demoted;
      for (size_t i : parenchyma) {
        if (!far[i].far) continue;
        if (fix) {
          structures[i].role = StructureRole::kOther;
          structures[i].visible = false;
        }
        demoted += (demoted.empty() ? "'" : ", '") + structures[i].name + "'";
      }
      w += fix ? "; the far one (" + demoted + ") is written as role \"other\", hidden: delete it or fix its frame"
               : "; the far one is " + demoted + ": run `twinlabel twin init` to write a description you can edit";
    } else {
      w += fix ? "; keep one as \"parenchyma\" and set the others' role (or delete them)"
               : "; run `twinlabel twin init` to write a description you can edit";
    }
    warnings.push_back(w);
  }

  return warnings;
}

StatusOr<TwinGuess> GuessTwin(const std::vector<std::string>& inputs, const std::string& out_path,
                              const TwinGuessOptions& options) {
  if (!options.Check()) return Status::Error("invalid twin guess options");
  if (inputs.empty()) return Status::Error("give a folder of meshes or mesh files");
  std::error_code ec;
  std::vector<std::string> files;
  std::string name;
  if (inputs.size() == 1 && fs::is_directory(inputs.front(), ec)) {
    for (const auto& entry : fs::directory_iterator(inputs.front(), ec))
      if (entry.is_regular_file(ec)) files.push_back(entry.path().string());
    if (ec) return Status::Error("cannot list the folder: " + ec.message()).WithContext(inputs.front());
    std::sort(files.begin(), files.end());
    name = fs::path(inputs.front()).lexically_normal().filename().string();
    if (name.empty()) name = fs::path(inputs.front()).lexically_normal().parent_path().filename().string();
  } else {
    std::set<std::string> styles;
    for (const std::string& in : inputs) {
      if (fs::is_directory(in, ec)) return Status::Error("give one folder, or mesh files, not both").WithContext(in);
      if (!fs::is_regular_file(in, ec)) return Status::Error("no such file").WithContext(in);
      files.push_back(in);
      for (const char* style : {"colours.txt", "colors.txt", "patient_defaults.json"}) {
        const fs::path beside = fs::path(in).parent_path() / style;
        if (fs::is_regular_file(beside, ec) && Lower(fs::path(in).filename().string()) != style)
          styles.insert(beside.string());
      }
    }
    files.insert(files.begin(), styles.begin(), styles.end());
    name = fs::path(inputs.front()).stem().string();
  }
  TwinLoadReport report;
  StatusOr<PatientTwin> twin = internal::ReadTwinFiles(files, name, &report);
  if (!twin.ok()) return twin.status().WithContext(inputs.size() == 1 ? inputs.front() : "the mesh files");
  TwinGuess guess;
  guess.warnings = report.warnings;
  guess.twin = std::move(twin).value();

  std::string units;
  std::vector<std::string> reviewed = ReviewTwinGuesses(&guess.twin, /*fix=*/true, &units, options);
  guess.warnings.insert(guess.warnings.end(), reviewed.begin(), reviewed.end());
  std::vector<TwinStructure>& structures = guess.twin.structures;

  // Paths relative to the description when below its folder, else absolute.
  const fs::path out_dir = fs::absolute(out_path, ec).lexically_normal().parent_path();
  for (TwinStructure& s : structures) {
    const fs::path source = fs::absolute(s.file, ec).lexically_normal();
    const fs::path rel = source.lexically_relative(out_dir);
    const bool inside = !rel.empty() && *rel.begin() != "..";
    s.file = inside ? rel.generic_string() : source.generic_string();
    guess.outside_paths = guess.outside_paths || !inside;
  }
  if (guess.outside_paths)
    guess.warnings.push_back("paths: some meshes are not below " + out_dir.string() +
                             ", so they are written as absolute paths; `twinlabel new` needs --allow-outside-paths "
                             "for this twin (or write the description beside the meshes)");
  guess.description = internal::TwinToJson(guess.twin);
  guess.description["units"] = units;
  return guess;
}

Status WriteTwinGuess(const std::string& out_path, const TwinGuess& guess) {
  const std::string tmp = out_path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) return Status::Error("cannot create the file").WithContext(tmp);
    out << guess.description.dump(2) << "\n";
    out.close();
    if (!out) return Status::Error("writing failed").WithContext(tmp);
  }
  std::error_code ec;
  fs::rename(tmp, out_path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return Status::Error("cannot write the file: " + ec.message()).WithContext(out_path);
  }
  return Status::Ok();
}

}  // namespace twinlabel
