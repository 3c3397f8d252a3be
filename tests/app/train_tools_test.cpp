// The training tools' own unit tests (tools/train/test_train_tools.py: JPEG augmentation, curriculum, backbones,
// the leave-one-patient-out table), run with Debian's /usr/bin/python3; skipped when it has no torch.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace twinlabel {
namespace {

TEST(TrainTools, PythonUnitTestsPass) {
  if (std::system("/usr/bin/python3 -c 'import torch, PIL, numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 lacks torch, PIL or numpy (Debian: python3-torch python3-pil python3-numpy)";
  const std::string cmd = "/usr/bin/python3 '" + std::string(TWINLABEL_SOURCE_DIR) +
                          "/tools/train/test_train_tools.py' 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  while (size_t n = std::fread(buf, 1, sizeof(buf), p)) out.append(buf, n);
  const int status = ::pclose(p);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("OK"), std::string::npos) << out;
}

}  // namespace
}  // namespace twinlabel
