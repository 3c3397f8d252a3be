#include "labelling/train_pipeline.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "assets/image_standardisation.h"
#include "core/child_process.h"
#include "labelling/dataset_export.h"
#include "labelling/export_util.h"
#include "labelling/sequence_context.h"
#include "tracking/pose_errors.h"
#include "tracking/pose_network_batch.h"
#include "tracking/pose_network_reference.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kExitMissingDeps = 3;  // train_pose_net.py's exit status when a module is missing
constexpr double kExportShare = 0.1;  // of the job's progress

// One exported sequence.
struct ExportedSequence {
  std::string project;   // project file
  int64_t sequence_id = 0;
  std::string sequence;  // name
  std::string patient;   // patient id, or the export name when the sequence has none
  std::string name;      // export folder name (the trainer's name for it)
  std::string dir;
};

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// Runs fn(sub_job) on a worker thread while forwarding `job`'s cancel to it and its progress into
// [base, base + share] of `job`.
Status RunNested(Job& job, double base, double share, const std::function<Status(Job&)>& fn) {
  Job sub;
  Status status;
  std::atomic<bool> finished{false};
  std::thread worker([&] {
    status = fn(sub);
    finished = true;
  });
  while (!finished) {
    if (job.IsCancelRequested()) sub.RequestCancel();
    job.SetProgress(base + share * sub.progress());
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  worker.join();
  job.SetProgress(base + share);
  return status;
}

// The trainer's "epoch I/N" line -> I / N, else a negative value.
double EpochFraction(const std::string& line) {
  int i = 0, n = 0;
  if (std::sscanf(line.c_str(), "epoch %d/%d", &i, &n) == 2 && n > 0) return static_cast<double>(i) / n;
  return -1;
}

StatusOr<json> ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open " + path);
  try {
    return json::parse(in);
  } catch (const std::exception& e) {
    return Status::Error(path + ": " + e.what());
  }
}

StatusOr<Rigid3> PoseFromJson(const json& j) {
  if (!j.contains("R") || !j.contains("t") || j["R"].size() != 9 || j["t"].size() != 3)
    return Status::Error("a pose needs R (9 numbers) and t (3)");
  std::array<double, 9> r{};
  for (size_t i = 0; i < 9; ++i) r[i] = j["R"][i].get<double>();
  return Rigid3::FromRowMajor(r, Eigen::Vector3d(j["t"][0].get<double>(), j["t"][1].get<double>(),
                                                          j["t"][2].get<double>()));
}

// Runs the trainer with `args`; lines go to `log` and `log_path`; "epoch I/N" lines move `job` within
// [base, base + share]. A missing-module exit gives the trainer's own message.
Status RunTrainer(const TrainOptions& o, const std::vector<std::string>& args, const std::string& log_path, Job& job,
                  double base, double share, const std::function<void(const std::string&)>& log) {
  std::vector<std::string> argv = {o.python, o.trainer};
  argv.insert(argv.end(), args.begin(), args.end());
  std::ofstream log_file;
  if (!log_path.empty()) log_file.open(log_path);
  std::vector<std::string> tail;
  auto on_line = [&](const std::string& line, bool) {
    if (log_file) log_file << line << "\n" << std::flush;
    if (log) log(line);
    tail.push_back(line);
    if (tail.size() > 6) tail.erase(tail.begin());
    if (const double f = EpochFraction(line); f >= 0) {
      job.SetProgress(base + share * f);
      job.SetStatusText(line.substr(0, line.find(" loss")));
    }
  };
  auto r = RunChildProcess(argv, on_line, [&] { return job.IsCancelRequested(); });
  if (!r.ok()) return r.status().WithContext("the trainer (--python " + o.python + ")");
  if (r->cancelled) return CancelledStatus();
  if (r->exit_code == 0) return Status::Ok();
  std::string last;
  for (const std::string& l : tail) last += "\n  " + l;
  if (r->exit_code == kExitMissingDeps && !tail.empty()) return Status::Error(tail.back());
  return Status::Error("the trainer " + o.trainer + " failed (" +
                       (r->signal ? "signal " + std::to_string(r->signal) : "exit " + std::to_string(r->exit_code)) +
                       "); its last lines:" + last);
}

// Every sequence of every project: registered to the prototype (else the whole list of what to register).
StatusOr<std::vector<ExportedSequence>> PlanExports(const TrainOptions& o) {
  std::vector<ExportedSequence> plan;
  std::string unregistered;
  std::set<std::string> names;
  for (const std::string& project : o.projects) {
    auto store = ProjectStore::Open(project, OpenMode::kReadOnly);
    if (!store.ok()) return store.status();
    auto sequences = (*store)->ListSequences();
    if (!sequences.ok()) return sequences.status();
    if (sequences->empty()) return Status::Error("project " + project + " has no sequences");
    for (const SequenceRecord& seq : *sequences) {
      auto ctx = LoadSequenceContext(**store, seq, /*open_video=*/false);
      if (!ctx.ok()) return ctx.status().WithContext(project + ", sequence " + seq.name);
      const Status registered = RequirePrototypeRegistration(
          **store, *ctx, project,
          "the network learns poses in the shape prototype's frame (without it every patient's labels are in its "
          "own mesh coordinates and the model comes out several times worse)");
      if (!registered.ok()) {
        unregistered += (unregistered.empty() ? "" : "\n") + registered.message();
        continue;
      }
      ExportedSequence e;
      e.project = project;
      e.sequence_id = seq.id;
      e.sequence = seq.name;
      // Named after the patient (else the project file) and the sequence: the trainer's name for the export.
      const std::string owner = seq.patient_id.empty() ? fs::path(project).stem().string() : seq.patient_id;
      std::string base = export_util::SafeName(owner + "-" + seq.name);
      e.name = base;
      for (int k = 2; names.count(e.name); ++k) e.name = base + "-" + std::to_string(k);
      names.insert(e.name);
      e.patient = seq.patient_id.empty() ? e.name : seq.patient_id;
      e.dir = (fs::path(o.out_dir) / "data" / e.name).string();
      plan.push_back(e);
    }
  }
  if (!unregistered.empty()) return Status::Error(unregistered);
  return plan;
}

// The Table-1 figures of one held-out patient: the fold's model (OpenCV) on each of its sequences' exported frames,
// read from the video and compared with the exported labels, beside the card's mean pose.
Status MeasureHeldOut(const std::vector<const ExportedSequence*>& held_out, PoseNetwork& network,
                      TrainFoldResult* fold) {
  std::vector<double> t, r, v, o, bt, br, bv;
  for (const ExportedSequence* e : held_out) {
    auto manifest = ReadJsonFile((fs::path(e->dir) / "manifest.json").string());
    if (!manifest.ok()) return manifest.status();
    std::vector<int64_t> frames;
    std::map<int64_t, PoseLabel> labels;
    for (const json& f : manifest->at("frames")) {
      auto pose = PoseFromJson(f.at("cam_from_twin"));
      if (!pose.ok()) return pose.status().WithContext(e->dir + "/manifest.json");
      frames.push_back(f.at("frame").get<int64_t>());
      labels[frames.back()] = {*pose, f.value("source", std::string())};
    }
    auto store = ProjectStore::Open(e->project, OpenMode::kReadOnly);
    if (!store.ok()) return store.status();
    auto seq = (*store)->FindSequence(std::to_string(e->sequence_id));
    if (!seq.ok()) return seq.status();
    auto ctx = LoadSequenceContext(**store, *seq, /*open_video=*/true);
    if (!ctx.ok()) return ctx.status().WithContext("sequence " + e->sequence);
    auto batch = RunPoseNetworkBatch(network, *ctx->video, ctx->camera, ctx->twin, frames, labels);
    if (!batch.ok()) return batch.status().WithContext("sequence " + e->sequence);
    fold->frames_outside_training_range += batch->FramesOutsideTrainingRange();
    const PoseErrorReference reference = MakePoseErrorReference(ctx->twin);
    std::optional<Rigid3> baseline;
    if (network.card().mean_pose)
      baseline = network.card().frame == PoseNetworkFrame::kPrototype
                     ? *network.card().mean_pose * ctx->twin.prototype_from_twin.value_or(Rigid3::Identity())
                     : *network.card().mean_pose;
    for (const LearnedFrameResult& f : batch->frames) {
      if (!f.error) continue;
      t.push_back(f.error->translation_mm);
      r.push_back(f.error->rotation_deg);
      v.push_back(f.error->vertex_mm);
      o.push_back(f.error->origin_translation_mm);
      if (baseline) {
        const PoseError b = ComparePoses(reference, *baseline, labels.at(f.frame).cam_from_twin);
        bt.push_back(b.translation_mm);
        br.push_back(b.rotation_deg);
        bv.push_back(b.vertex_mm);
      }
    }
    fold->exports.push_back(e->dir);
  }
  fold->frames = static_cast<int64_t>(v.size());
  fold->translation_mm = Summarise(t);
  fold->rotation_deg = Summarise(r);
  fold->vertex_mm = Summarise(v);
  fold->origin_translation_mm = Summarise(o);
  fold->baseline_translation_mm = Summarise(bt);
  fold->baseline_rotation_deg = Summarise(br);
  fold->baseline_vertex_mm = Summarise(bv);
  return Status::Ok();
}

// Loads the model a trainer run wrote into `dir` and checks it in OpenCV against PyTorch's reference outputs.
StatusOr<PoseNetwork> LoadAndVerify(const std::string& dir, double* max_diff) {
  const std::string model = (fs::path(dir) / "pose_net.onnx").string();
  auto network = PoseNetwork::Load(model);
  if (!network.ok()) return network.status();
  auto cmp = CompareWithReferenceOutputs(*network, (fs::path(dir) / "reference" / "reference.json").string());
  if (!cmp.ok()) return cmp.status();
  *max_diff = cmp->max_abs_diff;
  if (!cmp->ok())
    return Status::Error("model " + model + " gives other outputs in OpenCV than in PyTorch (max difference " +
                         Fmt("%.3g", cmp->max_abs_diff) + ", tolerance " + Fmt("%.3g", cmp->tolerance) +
                         "): the ONNX export is not faithful; do not use it");
  return network;
}

}  // namespace

bool TrainOptions::Check() const {
  return !projects.empty() && !out_dir.empty() && !(lopo && !holdout.empty()) && epochs >= 0 && size >= 16 &&
         size <= 1024 && width >= 2 && stride >= 1 && threads >= 1 && export_threads >= 1 && !python.empty() &&
         !trainer.empty() && !backbone.empty();
}

StatusOr<TrainResult> RunTraining(const TrainOptions& o, Job& job, const std::function<void(const std::string&)>& log) {
  if (!o.Check())
    return Status::Error("train options: need projects, --out, not both --holdout and --lopo, epochs >= 0, size "
                         "16-1024, width >= 2, stride >= 1, threads >= 1");
  const auto start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& line) {
    if (log) log(line);
  };
  if (!fs::is_regular_file(o.trainer)) return Status::Error("trainer " + o.trainer + " does not exist");
  auto plan = PlanExports(o);
  if (!plan.ok()) return plan.status();
  std::vector<std::string> patients;
  for (const ExportedSequence& e : *plan)
    if (std::find(patients.begin(), patients.end(), e.patient) == patients.end()) patients.push_back(e.patient);
  std::vector<std::string> held_out_patients;
  if (o.lopo) {
    if (patients.size() < 2) return Status::Error("--lopo needs at least two patients; the projects hold one");
    held_out_patients = patients;
  } else if (!o.holdout.empty()) {
    if (std::find(patients.begin(), patients.end(), o.holdout) == patients.end()) {
      std::string list;
      for (const std::string& p : patients) list += (list.empty() ? "" : ", ") + p;
      return Status::Error("--holdout " + o.holdout + ": no such patient (the projects hold " + list + ")");
    }
    if (patients.size() < 2) return Status::Error("--holdout leaves no patient to train on");
    held_out_patients = {o.holdout};
  }
  // The trainer's packages before the export: a missing torch should not wait for a long export.
  job.SetStatusText("checking the trainer's packages");
  if (Status s = RunTrainer(o, {"--check-deps"}, "", job, 0, 0, {}); !s.ok()) return s;
  if (Status s = export_util::MakeDirs(o.out_dir); !s.ok()) return s;

  // Export every sequence with one K_default (the first sequence's), PNG so OpenCV sees the trained pixels.
  TrainResult result;
  std::optional<Eigen::Matrix3d> K_default;
  for (size_t i = 0; i < plan->size(); ++i) {
    const ExportedSequence& e = (*plan)[i];
    job.SetStatusText("exporting " + e.name);
    auto store = ProjectStore::Open(e.project, OpenMode::kReadOnly);
    if (!store.ok()) return store.status();
    auto seq = (*store)->FindSequence(std::to_string(e.sequence_id));
    if (!seq.ok()) return seq.status();
    if (!K_default) K_default = DefaultStandardIntrinsics(SequenceCamera(*seq), o.size);
    DatasetExportOptions eo;
    eo.format = ExportFormat::kRegression;
    eo.out_dir = e.dir;
    eo.sequence = std::to_string(e.sequence_id);
    eo.size = o.size;
    eo.image_ext = ".png";
    eo.threads = o.export_threads;
    eo.K_default = K_default;
    int64_t exported = 0;
    const double base = kExportShare * static_cast<double>(i) / static_cast<double>(plan->size());
    Status s = RunNested(job, base, kExportShare / static_cast<double>(plan->size()), [&](Job& sub) -> Status {
      auto r = ExportDataset(**store, eo, sub);
      if (!r.ok()) return r.status();
      exported = r->frames_written + r->frames_verified_existing;
      return Status::Ok();
    });
    if (job.IsCancelRequested()) return CancelledStatus();
    if (!s.ok()) return s.WithContext("export of " + e.project + ", sequence " + e.sequence);
    if (exported == 0)
      return Status::Error(e.project + ", sequence " + e.sequence + ": no frame has a label the image supports (see " +
                           e.dir + "/excluded.json); label or review it, or leave the project out");
    say("exported " + e.name + " (patient " + e.patient + "): " + std::to_string(exported) + " frames");
    result.exports.push_back(e.dir);
  }

  std::vector<std::string> common = {"--exports"};
  common.insert(common.end(), result.exports.begin(), result.exports.end());
  auto add_settings = [&](std::vector<std::string>& args) {
    for (const std::string& a : {std::string("--epochs"), std::to_string(o.epochs), std::string("--backbone"),
                                 o.backbone, std::string("--width"), std::to_string(o.width),
                                 std::string("--stride"), std::to_string(o.stride), std::string("--threads"),
                                 std::to_string(o.threads), std::string("--seed"), std::to_string(o.seed)})
      args.push_back(a);
    args.insert(args.end(), o.trainer_args.begin(), o.trainer_args.end());
  };

  const size_t runs = std::max<size_t>(held_out_patients.size(), 1);
  const double run_share = (1.0 - kExportShare) / static_cast<double>(runs);
  if (held_out_patients.empty()) {
    const std::string dir = (fs::path(o.out_dir) / "model").string();
    std::vector<std::string> args = common;
    args.insert(args.end(), {"--out", dir});
    add_settings(args);
    say("training on every patient (" + std::to_string(patients.size()) + ")");
    if (Status s = export_util::MakeDirs(dir); !s.ok()) return s;
    if (Status s = RunTrainer(o, args, (fs::path(dir) / "train.log").string(), job, kExportShare, run_share, log);
        !s.ok())
      return s;
    auto network = LoadAndVerify(dir, &result.model_reference_max_diff);
    if (!network.ok()) return network.status();
    result.model = (fs::path(dir) / "pose_net.onnx").string();
  }
  for (size_t k = 0; k < held_out_patients.size(); ++k) {
    const auto fold_start = std::chrono::steady_clock::now();
    const std::string& patient = held_out_patients[k];
    TrainFoldResult fold;
    fold.patient = patient;
    const std::string dir = (fs::path(o.out_dir) / "folds" / export_util::SafeName(patient)).string();
    if (Status s = export_util::MakeDirs(dir); !s.ok()) return s;
    std::vector<std::string> args = common;
    args.push_back("--val");
    std::vector<const ExportedSequence*> held_out;
    for (const ExportedSequence& e : *plan)
      if (e.patient == patient) args.push_back(e.name), held_out.push_back(&e);
    args.insert(args.end(), {"--out", dir});
    add_settings(args);
    say("fold " + std::to_string(k + 1) + "/" + std::to_string(held_out_patients.size()) + ": holding out patient " +
        patient);
    const double base = kExportShare + run_share * static_cast<double>(k);
    if (Status s = RunTrainer(o, args, (fs::path(dir) / "train.log").string(), job, base, 0.9 * run_share, log);
        !s.ok())
      return s.WithContext("fold " + patient);
    job.SetStatusText("checking the model of fold " + patient + " in OpenCV");
    auto network = LoadAndVerify(dir, &fold.reference_max_diff);
    if (!network.ok()) return network.status().WithContext("fold " + patient);
    fold.model = (fs::path(dir) / "pose_net.onnx").string();
    if (Status s = MeasureHeldOut(held_out, *network, &fold); !s.ok()) return s.WithContext("fold " + patient);
    // The trainer's own figure (PyTorch on the exported images), frame-weighted over the patient's exports.
    auto card = ReadJsonFile((fs::path(dir) / "pose_net.card.json").string());
    if (!card.ok()) return card.status();
    double sum = 0, n = 0;
    for (const json& ev : card->at("training").at("evaluation")) {
      sum += ev.at("vertex_mm").get<double>() * ev.at("frames").get<double>();
      n += ev.at("frames").get<double>();
    }
    fold.pytorch_vertex_mm = n > 0 ? sum / n : 0;
    fold.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - fold_start).count();
    say("fold " + patient + ": " + std::to_string(fold.frames) + " frames, vertex error " +
        Fmt("%.2f", fold.vertex_mm.mean) + " mm (mean pose " + Fmt("%.2f", fold.baseline_vertex_mm.mean) +
        " mm), OpenCV = PyTorch within " + Fmt("%.2g", fold.reference_max_diff));
    result.folds.push_back(std::move(fold));
    job.SetProgress(base + run_share);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string table = TrainTable(result);
  if (Status s = export_util::WriteTextAtomic((fs::path(o.out_dir) / "table1.md").string(), table); !s.ok()) return s;
  if (Status s = export_util::WriteTextAtomic((fs::path(o.out_dir) / "train_report.json").string(),
                                              TrainResultToJson(result).dump(1) + "\n");
      !s.ok())
    return s;
  return result;
}

std::string TrainTable(const TrainResult& result) {
  if (result.folds.empty()) return "no held-out patient (use --holdout PATIENT or --lopo for Table 1)\n";
  std::string text =
      "| held-out patient | frames | translation mm | rotation deg | vertex mm | mean-pose vertex mm | ratio |\n"
      "|---|---|---|---|---|---|---|\n";
  std::vector<double> cols[6];
  for (const TrainFoldResult& f : result.folds) {
    const double ratio = f.baseline_vertex_mm.mean > 0 ? f.vertex_mm.mean / f.baseline_vertex_mm.mean : 0;
    text += "| " + f.patient + " | " + std::to_string(f.frames) + " | " + Fmt("%.2f", f.translation_mm.mean) + " | " +
            Fmt("%.2f", f.rotation_deg.mean) + " | " + Fmt("%.2f", f.vertex_mm.mean) + " +- " +
            Fmt("%.2f", f.vertex_mm.sd) + " | " + Fmt("%.2f", f.baseline_vertex_mm.mean) + " | " +
            Fmt("%.2f", ratio) + " |\n";
    const double values[6] = {static_cast<double>(f.frames), f.translation_mm.mean, f.rotation_deg.mean,
                              f.vertex_mm.mean, f.baseline_vertex_mm.mean, ratio};
    for (int c = 0; c < 6; ++c) cols[c].push_back(values[c]);
  }
  if (result.folds.size() >= 2) {
    ErrorStats s[6];
    for (int c = 0; c < 6; ++c) s[c] = Summarise(cols[c]);
    for (int row = 0; row < 2; ++row) {
      auto cell = [&](int c, const char* format) { return Fmt(format, row == 0 ? s[c].mean : s[c].sd); };
      text += std::string(row == 0 ? "| **mean** | " : "| **std** | ") + cell(0, "%.1f") + " | " + cell(1, "%.2f") +
              " | " + cell(2, "%.2f") + " | " + cell(3, "%.2f") + " | " + cell(4, "%.2f") + " | " + cell(5, "%.2f") +
              " |\n";
    }
  }
  return text;
}

nlohmann::json TrainResultToJson(const TrainResult& result) {
  auto stats = [](const ErrorStats& s) { return json{{"n", s.n}, {"mean", s.mean}, {"sd", s.sd}, {"max", s.max}}; };
  json folds = json::array();
  for (const TrainFoldResult& f : result.folds)
    folds.push_back({{"patient", f.patient},
                     {"model", f.model},
                     {"exports", f.exports},
                     {"frames", f.frames},
                     {"translation_mm", stats(f.translation_mm)},
                     {"rotation_deg", stats(f.rotation_deg)},
                     {"vertex_mm", stats(f.vertex_mm)},
                     {"translation_at_file_origin_mm", stats(f.origin_translation_mm)},
                     {"mean_pose_translation_mm", stats(f.baseline_translation_mm)},
                     {"mean_pose_rotation_deg", stats(f.baseline_rotation_deg)},
                     {"mean_pose_vertex_mm", stats(f.baseline_vertex_mm)},
                     {"frames_outside_training_range", f.frames_outside_training_range},
                     {"opencv_pytorch_max_diff", f.reference_max_diff},
                     {"pytorch_vertex_mm", f.pytorch_vertex_mm},
                     {"seconds", f.seconds}});
  json doc = {{"exports", result.exports},
              {"folds", folds},
              {"seconds", result.seconds},
              {"errors", "docs/metrics.md: translation at the twin's centroid, geodesic rotation, mean vertex error"}};
  if (!result.model.empty()) {
    doc["model"] = result.model;
    doc["opencv_pytorch_max_diff"] = result.model_reference_max_diff;
  }
  return doc;
}

}  // namespace twinlabel
