// The GUI test scripts (ui/input_script.h): parsing into window events, errors that name the line, and the player
// waiting for the queue to drain, for frames and for background jobs.
#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include "ui/input_script.h"

namespace twinlabel::ui {
namespace {

using Kind = InputEvent::Kind;

TEST(InputScript, KeysWithModifiersPressAndReleaseInOrder) {
  auto script = ParseInputScript("# a comment\nkey ctrl+shift+z   # redo\n\nkey KP_7\n");
  ASSERT_TRUE(script.ok()) << script.status().message();
  ASSERT_EQ(script->size(), 2u);
  const auto& e = (*script)[0].events;
  ASSERT_EQ(e.size(), 6u);
  EXPECT_EQ(e[0].code, GLFW_KEY_LEFT_CONTROL);
  EXPECT_EQ(e[0].action, GLFW_PRESS);
  EXPECT_EQ(e[1].code, GLFW_KEY_LEFT_SHIFT);
  EXPECT_EQ(e[2].code, GLFW_KEY_Z);
  EXPECT_EQ(e[2].action, GLFW_PRESS);
  EXPECT_EQ(e[2].mods, GLFW_MOD_CONTROL | GLFW_MOD_SHIFT);
  EXPECT_EQ(e[3].code, GLFW_KEY_Z);
  EXPECT_EQ(e[3].action, GLFW_RELEASE);
  EXPECT_EQ(e[4].code, GLFW_KEY_LEFT_SHIFT);  // released in reverse order
  EXPECT_EQ(e[5].code, GLFW_KEY_LEFT_CONTROL);
  EXPECT_EQ((*script)[0].line, 2);
  EXPECT_EQ((*script)[1].events[0].code, GLFW_KEY_KP_7);
  EXPECT_EQ(KeyCodeFromName("PageDown"), GLFW_KEY_PAGE_DOWN);
  EXPECT_EQ(KeyCodeFromName("f12"), GLFW_KEY_F12);
  EXPECT_EQ(KeyCodeFromName("nope"), -1);
}

TEST(InputScript, ClicksDragsScrollAndText) {
  auto script = ParseInputScript("click 10 20 right\ndrag 100 100 148 124 ctrl\nscroll -2\ntype a?\n");
  ASSERT_TRUE(script.ok()) << script.status().message();
  const auto& click = (*script)[0].events;
  ASSERT_EQ(click.size(), 3u);
  EXPECT_EQ(click[0].kind, Kind::kMousePos);
  EXPECT_DOUBLE_EQ(click[0].x, 10);
  EXPECT_EQ(click[1].kind, Kind::kMouseButton);
  EXPECT_EQ(click[1].code, GLFW_MOUSE_BUTTON_RIGHT);
  const auto& drag = (*script)[1].events;
  ASSERT_EQ(drag.size(), 1u + 1 + 1 + 12 + 1 + 1);  // ctrl, move, press, 12 moves, release, ctrl up
  EXPECT_EQ(drag.front().code, GLFW_KEY_LEFT_CONTROL);
  EXPECT_EQ(drag[2].kind, Kind::kMouseButton);
  EXPECT_EQ(drag[2].action, GLFW_PRESS);
  EXPECT_DOUBLE_EQ(drag[14].x, 148);
  EXPECT_DOUBLE_EQ(drag[14].y, 124);
  EXPECT_EQ(drag[15].action, GLFW_RELEASE);
  EXPECT_EQ(drag.back().action, GLFW_RELEASE);
  EXPECT_DOUBLE_EQ((*script)[2].events[0].y, -2);
  ASSERT_EQ((*script)[3].events.size(), 2u);
  EXPECT_EQ((*script)[3].events[1].code, '?');
}

TEST(InputScript, PressMovesReleaseMakeASlowDragOneCommandEach) {
  auto script = ParseInputScript("press 5 6\nmove 7 8\nrelease 9 10 right\n");
  ASSERT_TRUE(script.ok()) << script.status().message();
  ASSERT_EQ(script->size(), 3u);
  const auto& press = (*script)[0].events;
  ASSERT_EQ(press.size(), 2u);
  EXPECT_DOUBLE_EQ(press[0].x, 5);
  EXPECT_EQ(press[1].code, GLFW_MOUSE_BUTTON_LEFT);
  EXPECT_EQ(press[1].action, GLFW_PRESS);
  const auto& release = (*script)[2].events;
  EXPECT_DOUBLE_EQ(release[0].y, 10);
  EXPECT_EQ(release[1].code, GLFW_MOUSE_BUTTON_RIGHT);
  EXPECT_EQ(release[1].action, GLFW_RELEASE);
  EXPECT_FALSE(ParseInputScript("press 5\n").ok());
  EXPECT_FALSE(ParseInputScript("release 1 2 sideways\n").ok());
}

TEST(InputScript, ErrorsNameTheLine) {
  for (const char* bad : {"key\n", "key hyper+k\n", "key 1\nkey nokey\n", "click 10\n", "drag 1 2 3 4 sideways\n",
                          "wait\n", "wait soon\n", "wait 3 more\n", "jump 4\n"}) {
    auto script = ParseInputScript(bad);
    EXPECT_FALSE(script.ok()) << bad;
    if (!script.ok()) EXPECT_NE(script.status().message().find("script line "), std::string::npos) << bad;
  }
  EXPECT_FALSE(LoadInputScript("/nonexistent/script.txt").ok());
}

TEST(InputScript, PlayerWaitsForTheQueueFramesAndJobs) {
  auto script = ParseInputScript("key k\nwait 2\nkey ctrl+t\nwait jobs\nkey q\nquit\nkey x\n");
  ASSERT_TRUE(script.ok());
  ScriptPlayer player(std::move(script).value());
  EXPECT_EQ(player.Next(true, false).size(), 2u);  // k down, up
  EXPECT_TRUE(player.Next(false, false).empty());  // the queue has not drained
  EXPECT_TRUE(player.Next(true, false).empty());   // wait 2: frame 1
  EXPECT_TRUE(player.Next(true, false).empty());   // frame 2
  EXPECT_EQ(player.Next(true, false).size(), 4u);  // ctrl+t
  EXPECT_TRUE(player.Next(true, false).empty());   // wait jobs: one frame for the job to start
  EXPECT_TRUE(player.Next(true, true).empty());    // busy
  EXPECT_TRUE(player.Next(true, true).empty());
  EXPECT_FALSE(player.done());
  EXPECT_EQ(player.Next(true, false).size(), 2u);  // done: key q
  EXPECT_TRUE(player.Next(true, false).empty());   // quit: the rest is skipped
  EXPECT_TRUE(player.done());
}

}  // namespace
}  // namespace twinlabel::ui
