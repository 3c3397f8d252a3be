#include "app/learned_model_identity.h"

#include <cstdint>
#include <cstdio>
#include <fstream>

#include "tracking/pose_network.h"

namespace twinlabel::app {
namespace {

constexpr uint64_t kFnvOffset = 1469598103934665603ull;
constexpr uint64_t kFnvPrime = 1099511628211ull;

// Folds the bytes of `path` into the FNV-1a hash `h`.
Status HashFile(const std::string& path, uint64_t* h) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error("cannot read " + path + " to identify the model");
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      *h ^= static_cast<unsigned char>(buf[i]);
      *h *= kFnvPrime;
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<LearnedModelIdentity> IdentifyLearnedModel(const std::string& model_path, const std::string& card_path) {
  const std::string card = card_path.empty() ? DefaultCardPath(model_path) : card_path;
  StatusOr<PoseNetworkCard> parsed = ReadPoseNetworkCard(card);
  if (!parsed.ok()) return parsed.status();
  uint64_t h = kFnvOffset;
  if (Status s = HashFile(model_path, &h); !s.ok()) return s;
  h ^= 0xff;  // a separator, so that bytes moved between the two files change the digest
  h *= kFnvPrime;
  if (Status s = HashFile(card, &h); !s.ok()) return s;
  char hex[24];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  LearnedModelIdentity id;
  id.path = model_path;
  id.version = parsed->version;
  id.digest = std::string("fnv1a64:") + hex;
  return id;
}

}  // namespace twinlabel::app
