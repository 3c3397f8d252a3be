#pragma once
// A bounded, line-by-line check of YAML text before OpenCV's FileStorage parser sees it. OpenCV 4.6's YAML
// parser loops for ever on some malformed layouts (found by fuzzing, docs/reliability.md); the layouts it hangs on
// are never written by calibration tools, so they are refused here with a message naming the line.
#include <string>

#include "core/status.h"

namespace twinlabel {

// Ok when `text` (the whole file, without OpenCV's "%YAML" directive added) is one YAML document whose first key
// starts in column 0 and which holds no document marker ("---", "...") except one "---" before the first key.
// Linear in the text's length.
Status CheckYamlLayoutForOpenCv(const std::string& text);

}  // namespace twinlabel
