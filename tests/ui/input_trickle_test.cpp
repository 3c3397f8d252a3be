#include "ui/input_trickle.h"

#include <gtest/gtest.h>

namespace twinlabel::ui {
namespace {

using Kind = InputEvent::Kind;
constexpr int kPress = 1, kRelease = 0, kRepeat = 2;
constexpr int kKeyZ = 90, kKeyCtrl = 341, kKeyRight = 262;

InputEvent Key(int key, int action) { return {Kind::kKey, key, 0, action}; }
InputEvent Button(int b, int action) { return {Kind::kMouseButton, b, 0, action}; }
InputEvent Move(double x, double y) { return {Kind::kMousePos, 0, 0, 0, 0, x, y}; }
InputEvent Char(int c) { return {Kind::kChar, c}; }

// The frames a queue is delivered in: the number of events each one takes.
std::vector<size_t> Frames(std::deque<InputEvent> q) {
  std::vector<size_t> sizes;
  while (!q.empty()) {
    const size_t n = TakeFrameEvents(q).size();
    if (n == 0) break;  // would spin forever
    sizes.push_back(n);
  }
  return sizes;
}

TEST(InputTrickle, EmptyQueueGivesNothing) {
  std::deque<InputEvent> q;
  EXPECT_TRUE(TakeFrameEvents(q).empty());
}

TEST(InputTrickle, TapWithinOneFrameIsSeenPressedThenReleased) {
  std::deque<InputEvent> q = {Key(kKeyRight, kPress), Key(kKeyRight, kRelease)};
  const auto first = TakeFrameEvents(q);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].action, kPress);
  const auto second = TakeFrameEvents(q);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0].action, kRelease);
  EXPECT_TRUE(q.empty());
}

TEST(InputTrickle, ThreeQuickTapsTakeSixFrames) {
  std::deque<InputEvent> q;
  for (int i = 0; i < 3; ++i) {
    q.push_back(Key(kKeyRight, kPress));
    q.push_back(Key(kKeyRight, kRelease));
  }
  EXPECT_EQ(Frames(q), (std::vector<size_t>{1, 1, 1, 1, 1, 1}));
}

TEST(InputTrickle, ChordArrivesTogetherSoTheShortcutSeesBothKeysDown) {
  // Ctrl+Z pressed and released within one frame: Ctrl and Z down together, then both up.
  std::deque<InputEvent> q = {Key(kKeyCtrl, kPress), Key(kKeyZ, kPress), Key(kKeyZ, kRelease),
                              Key(kKeyCtrl, kRelease)};
  const auto first = TakeFrameEvents(q);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(first[0].code, kKeyCtrl);
  EXPECT_EQ(first[1].code, kKeyZ);
  EXPECT_EQ(first[1].action, kPress);
  EXPECT_EQ(TakeFrameEvents(q).size(), 2u);
}

TEST(InputTrickle, ModifierReleasedFirstStillHoldsForThePress) {
  // xdotool's shift+Right: Shift down, Right down, Shift up, Right up. Right must be seen with Shift held.
  constexpr int kKeyShift = 340;
  std::deque<InputEvent> q = {Key(kKeyShift, kPress), Key(kKeyRight, kPress), Key(kKeyShift, kRelease),
                              Key(kKeyRight, kRelease)};
  const auto first = TakeFrameEvents(q);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(first[1].code, kKeyRight);
  EXPECT_EQ(first[1].action, kPress);
  EXPECT_EQ(TakeFrameEvents(q).size(), 2u);  // both releases together
}

TEST(InputTrickle, RepeatsDoNotSplitFrames) {
  std::deque<InputEvent> q = {Key(kKeyRight, kPress), Key(kKeyRight, kRepeat), Key(kKeyRight, kRepeat)};
  EXPECT_EQ(Frames(q), (std::vector<size_t>{3}));
}

TEST(InputTrickle, MotionArrivesInOneFrame) {
  std::deque<InputEvent> q;
  for (int i = 0; i < 20; ++i) q.push_back(Move(i, 2 * i));
  EXPECT_EQ(Frames(q), (std::vector<size_t>{20}));
}

TEST(InputTrickle, ClickKeepsItsPositionAndDragIsMovePressMoveRelease) {
  // Move to the target, press, drag, release, all within one slow frame.
  std::deque<InputEvent> q = {Move(10, 10), Button(0, kPress), Move(20, 10), Move(30, 10), Button(0, kRelease)};
  const auto a = TakeFrameEvents(q);  // the cursor arrives over the widget first
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].x, 10);
  const auto b = TakeFrameEvents(q);  // then the press, where the cursor is
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].kind, Kind::kMouseButton);
  EXPECT_EQ(b[0].action, kPress);
  const auto c = TakeFrameEvents(q);  // then the motion, with the button held
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[1].x, 30);
  const auto d = TakeFrameEvents(q);  // then the release
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].action, kRelease);
}

TEST(InputTrickle, DoubleClickIsFourFrames) {
  std::deque<InputEvent> q = {Button(0, kPress), Button(0, kRelease), Button(0, kPress), Button(0, kRelease)};
  EXPECT_EQ(Frames(q), (std::vector<size_t>{1, 1, 1, 1}));
}

TEST(InputTrickle, TypingKeepsCharactersInOrder) {
  std::deque<InputEvent> q = {Key('1', kPress), Char('1'), Key('1', kRelease), Key('2', kPress), Char('2'),
                              Key('2', kRelease)};
  std::string typed;
  size_t frames = 0, total = 0;
  while (!q.empty()) {
    for (const InputEvent& e : TakeFrameEvents(q)) {
      if (e.kind == Kind::kChar) typed += static_cast<char>(e.code);
      ++total;
    }
    ++frames;
  }
  EXPECT_EQ(typed, "12");
  EXPECT_EQ(total, 6u);
  EXPECT_GE(frames, 2u);
}

}  // namespace
}  // namespace twinlabel::ui
