#pragma once
// One line saying what an anomaly check found, for the workstation's Review section and flash line, e.g.
// "checked 300 frames: no flags" or "checked 300 frames: 3 new open flags (2 abrupt motion, 1 weak tracking),
// 1 re-opened; 2 reviews stand".
#include <string>

#include "labelling/anomaly_check.h"

namespace twinlabel {

std::string SummarizeAnomalyCheck(const AnomalyCheckResult& result);

}  // namespace twinlabel
