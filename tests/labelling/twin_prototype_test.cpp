// Storing the twin's registration to the shape prototype: through the store (audited, validated) and as an
// undoable edit.
#include <gtest/gtest.h>

#include <random>

#include "labelling/project_store.h"
#include "labelling/twin_prototype_command.h"
#include "labelling/undo_stack.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::RandomPose;
using testing_util::TempDir;

TEST(TwinPrototype, StoredUndoneAndRedoneThroughTheHistory) {
  TempDir dir;
  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  ASSERT_TRUE(store.ok()) << store.status().message();
  TwinRecord twin;
  twin.name = "kidney";
  twin.description_path = dir.File("twin.json");
  std::mt19937 rng(5);
  const Rigid3 first = RandomPose(rng), second = RandomPose(rng);
  twin.prototype_from_twin = first;
  const int64_t id = *(*store)->AddTwin(twin);
  UndoStack history(**store);
  ASSERT_TRUE(history.Apply(std::make_unique<TwinPrototypeCommand>(id, second)).ok());
  EXPECT_EQ(history.UndoLabel(), "Store prototype registration");
  // Another connection sees it at once.
  auto other = ProjectStore::Open((*store)->path(), OpenMode::kReadOnly);
  ASSERT_TRUE(other.ok());
  ASSERT_TRUE((*other)->GetTwin(id)->prototype_from_twin.has_value());
  EXPECT_TRUE((*other)->GetTwin(id)->prototype_from_twin->IsApprox(second, 1e-12, 1e-9));
  ASSERT_TRUE(history.Undo().ok());
  EXPECT_TRUE((*store)->GetTwin(id)->prototype_from_twin->IsApprox(first, 1e-12, 1e-9));
  ASSERT_TRUE(history.Redo().ok());
  EXPECT_TRUE((*store)->GetTwin(id)->prototype_from_twin->IsApprox(second, 1e-12, 1e-9));
  ASSERT_TRUE(history.Apply(std::make_unique<TwinPrototypeCommand>(id, std::nullopt)).ok());
  EXPECT_FALSE((*store)->GetTwin(id)->prototype_from_twin.has_value());
  ASSERT_TRUE(history.Undo().ok());
  EXPECT_TRUE((*store)->GetTwin(id)->prototype_from_twin->IsApprox(second, 1e-12, 1e-9));
  auto audit = (*store)->ReadAudit();
  ASSERT_TRUE(audit.ok());
  int prototype_rows = 0;
  for (const auto& row : *audit) prototype_rows += row.action.find("set_twin_prototype") != std::string::npos;
  EXPECT_EQ(prototype_rows, 5);  // store, undo, redo, clear, undo
}

TEST(TwinPrototype, BadPosesAndUnknownTwinsAreRefusedAndNothingChanges) {
  TempDir dir;
  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  ASSERT_TRUE(store.ok());
  TwinRecord twin;
  twin.name = "kidney";
  twin.description_path = dir.File("twin.json");
  const int64_t id = *(*store)->AddTwin(twin);
  Rigid3 nan_pose;
  nan_pose.translation.x() = std::numeric_limits<double>::quiet_NaN();
  const Status bad = (*store)->SetTwinPrototype(id, nan_pose);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("NaN"), std::string::npos) << bad.message();
  const Status missing = (*store)->SetTwinPrototype(id + 7, Rigid3::Identity());
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("no twin"), std::string::npos) << missing.message();
  EXPECT_FALSE((*store)->GetTwin(id)->prototype_from_twin.has_value());
}

}  // namespace
}  // namespace twinlabel
